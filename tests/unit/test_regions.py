"""The tracker's region search (tycho_tracker.regions): boxes, bands, and on simulated frames the same
detections as the full-frame search, new tags within the stated bound, lost tags found again."""
import cv2
import numpy as np
import yaml

from tycho_common.images import GreyFrame
from tycho_sim.arena import Arena
from tycho_common.aruco import MarkerDetector, marker_image
from tycho_tracker.regions import (ALL, FIRST, OTHERS, RegionSearch, detect_in_mosaic, detect_in_regions, frames_to_find,
                                   mosaic_layout, one_per_place)
from tycho_tracker.tracker import DEFAULTS, MarkerTracker, window_split

PIPELINE_DETECTOR = __import__('os').path.join(
    __import__('rospkg').RosPack().get_path('tycho_launchers'), 'config', 'tracker_detector.yaml')
BANDS = DEFAULTS['search_bands']   # the launch files' own
BOUND = frames_to_find(BANDS)


def test_mosaic_places_boxes_in_rows_and_maps_markers_back_to_the_image():
    places, size = mosaic_layout([(100, 50), (900, 60), (30, 30)], width=1024, border=8)
    assert places == [(8, 8), (8, 74), (924, 74)] and size == (962, 142)   # the second starts a new row
    detector = MarkerDetector()
    grey = np.full((600, 900), 200, np.uint8)
    truth = {}
    for tag_id, (x, y) in zip((3, 11, 29), ((100, 80), (600, 400), (820, 60))):
        grey[y:y + 40, x:x + 40] = cv2.resize(marker_image(detector.dictionary, tag_id, 6), (40, 40),
                                              interpolation=cv2.INTER_NEAREST)
        truth[tag_id] = detector.detect(grey[y - 20:y + 60, x - 20:x + 60])[1][0] + (x - 20, y - 20)
    boxes = [(70, 50, 170, 150), (570, 370, 670, 470), (790, 30, 890, 130)]
    ids, corners = detect_in_mosaic(detector.detect, grey, boxes)
    assert sorted(ids.tolist()) == [3, 11, 29]
    for tag_id, quad in zip(ids.tolist(), corners):
        assert np.abs(quad - truth[tag_id]).max() < 0.05
    # Boxes that overlap, and a band holding one of the tags: each tag once.
    ids, _ = detect_in_regions(detector.detect, grey, (0, 0, 900, 200), [(3, boxes[0]), (11, boxes[1]),
                                                                         (11, (560, 360, 680, 480))])
    assert sorted(ids.tolist()) == [3, 11, 29]
    # A band searched with its own detector (here one that finds nothing), or with the full one.
    nothing = lambda image, frame_side=None: (np.zeros(0, np.int64), np.zeros((0, 4, 2), np.float32))  # noqa: E731
    assert detect_in_regions(detector.detect, grey, (0, 0, 900, 200), [], nothing, nothing)[0].size == 0
    assert detect_in_regions(detector.detect, grey, (0, 0, 900, 200), [], nothing)[0].tolist() == [3, 29]
    # A band whose side cuts tag 3 (rows 80 … 120, the band ends at 90): its corners come from the box.
    ids, corners = detect_in_regions(detector.detect, grey, (0, 0, 900, 90), [(3, boxes[0])], detector.detect)
    assert ids.tolist() == [3] and np.abs(corners[0] - truth[3]).max() < 0.05


def test_bands_cover_the_image_and_a_tag_is_followed_where_it_goes():
    search = RegionSearch(bands=4, margin=10, overlap=64)
    rows = np.zeros(1220, bool)
    detectors = []
    for k in range(8):
        box, windows, boxes = search.boxes(k / 15.0, 1620, 1220)
        assert box[0] == 0 and box[2] == 1620 and boxes == []
        detectors.append(windows)
        if k:                                     # frame 0 (a new stream) is the whole image
            rows[box[1]:box[3]] = True
        search.update(k / 15.0, np.zeros(0, np.int64), np.zeros((0, 4, 2)))
    assert rows.all()
    # Then cycles of the four bands, with all thresholding windows but the first, then the first.
    assert detectors == [ALL] + [OTHERS] * 3 + [FIRST] * 4 and frames_to_find(4) == 8
    square = np.array([[100, 900], [120, 900], [120, 920], [100, 920]], float)
    search.update(0.3, np.array([5]), square[None])
    search.update(0.4, np.array([5]), square[None] + (10, 0))            # 100 px/s to the right
    # At 0.5 s it is predicted at x 120 … 140: a box holds that with the margin.
    search.frame = 1                                                      # band 1 (rows 241 … 642): away
    band, _, [(tag, b)] = search.boxes(0.5, 1620, 1220)
    assert tag == 5 and b[0] <= 100 and b[2] >= 150 and b[1] <= 890 and b[3] >= 930
    search.frame = 3                                                      # band 3 holds the box: no box
    assert search.boxes(0.5, 1620, 1220)[2] == []
    # Missed for a while (a marker the detector finds in some frames only): still searched where it goes.
    for k in range(1, 16):
        search.update(0.4 + k / 15.0, np.zeros(0, np.int64), np.zeros((0, 4, 2)))
    search.frame = 1
    _, _, [(tag, b)] = search.boxes(1.5, 1620, 1220)
    assert tag == 5 and b[0] <= 100 and b[2] >= 230                       # from where it was to x 220 … 240
    for k in range(16, 40):                                               # unseen for over 2 s: forgotten
        search.update(0.4 + k / 15.0, np.zeros(0, np.int64), np.zeros((0, 4, 2)))
    search.frame = 1
    assert search.boxes(3.1, 1620, 1220) == (search.band(1), OTHERS, [])


def test_a_stream_starts_with_the_whole_image_and_large_markers_widen_the_bands():
    search = RegionSearch(bands=6, overlap=64, lost_after=0.5)
    assert search.boxes(10.0, 160, 120) == ((0, 0, 160, 120), ALL, [])           # the first frame: all of it
    big = np.array([[[40, 20], [120, 20], [120, 100], [40, 100]]], float)  # an 80 px marker
    bands = []
    for k in range(6):                                                      # one cycle of bands ...
        search.update(10.0 + 0.1 * k, np.array([23]), big)
        bands.append(search.boxes(10.1 + 0.1 * k, 160, 120)[0])
    assert any(y0 <= 16 and y1 >= 104 for _, y0, _, y1 in bands)           # ... one holds it with a margin
    assert search.boxes(11.5, 160, 120) == ((0, 0, 160, 120), ALL, [])           # after a pause: all of it again
    search.update(11.0, np.zeros(0, np.int64), np.zeros((0, 4, 2)))
    assert search.boxes(11.1, 320, 240)[0] == (0, 0, 320, 240)              # a new image size: all of it


def test_the_band_cycles_split_the_full_detectors_thresholding_windows():
    first, others = window_split(MarkerDetector().parameters)            # Tycho's: 3, 5, 7, 9 px
    assert first == {'adaptiveThreshWinSizeMin': 3, 'adaptiveThreshWinSizeMax': 3}
    assert others == {'adaptiveThreshWinSizeMin': 5, 'adaptiveThreshWinSizeMax': 9}
    one = MarkerDetector(parameter_overrides={'adaptiveThreshWinSizeMin': 7, 'adaptiveThreshWinSizeMax': 7})
    assert window_split(one.parameters) == ({'adaptiveThreshWinSizeMin': 7, 'adaptiveThreshWinSizeMax': 7}, None)


def trackers():
    with open(PIPELINE_DETECTOR) as stream:
        config = yaml.safe_load(stream)
    full = MarkerTracker.from_config(dict(config, search='full'))
    regions = MarkerTracker.from_config(dict(config, search='regions', search_bands=BANDS))
    return full, regions


def free_spot(scene, candidates):
    """The first of `candidates` (world x, y) at least 12 cm from every body."""
    for x, y in candidates:
        if all(np.hypot(b.x - x, b.y - y) >= 0.12 for b in scene.bodies):
            return x, y
    raise AssertionError('no free spot')


def test_same_detections_as_the_full_frame_search_entering_leaving_and_reappearing():
    arena = Arena(robot_ids=range(20), seed=6, realism='clean', camera_output='rectified')
    full, regions = trackers()
    renderer = arena.renderers[0]                 # camera 0 sees half the arena: robots enter and leave it
    episode, last_full, waited, moved, found_again = {}, {}, [], None, False
    errors_full, errors_regions = [], []
    for k in range(120):
        if k == 60:                               # a robot taken away (occluded) ...
            hidden = arena.scene.bodies.pop(3)
        if k == 66:                               # ... and put back elsewhere in camera 0's view
            hidden.x, hidden.y = free_spot(arena.scene, [(-0.5, -0.6), (-1.0, 0.6), (-0.4, 0.5), (-1.1, -0.5)])
            arena.scene.bodies.insert(3, hidden)
            moved = hidden.tags[0].tag_id
        arena.step(1 / 15.0)
        grey = cv2.cvtColor(renderer.render(arena.scene, arena.frame), cv2.COLOR_BGR2GRAY)
        t = k / 15.0
        ids_full, corners_full = full.markers(grey, t)
        ids_regions, corners_regions = regions.markers(grey, t)
        seen_full, seen_regions = set(ids_full.tolist()), set(ids_regions.tolist())
        assert seen_regions <= seen_full, 'found only by the region search: %s' % (seen_regions - seen_full)
        for tag in seen_full:
            if k - last_full.get(tag, -10) > 1 or (tag == moved and k == 66):
                episode[tag] = k                  # came into view (again): the band search must find it
            last_full[tag] = k
        for tag in seen_full - seen_regions:
            waited.append(k - episode[tag])
            assert k - episode[tag] < BOUND, 'tag %d missed %d frames after it came into view' % (tag, k - episode[tag])
        found_again = found_again or (moved in seen_regions and k >= 66)
        truth = {t.tag_id: t.corners[renderer.camera.name] for t in arena.ground_truth()
                 if renderer.camera.name in t.corners}
        for errors, ids, corners in ((errors_full, ids_full, corners_full), (errors_regions, ids_regions, corners_regions)):
            errors += [float(np.abs(quad - truth[tag]).max()) for tag, quad in zip(ids.tolist(), corners) if tag in truth]
    assert moved is not None and found_again, 'the robot put back elsewhere was found again'
    p95_full, p95_regions = np.percentile(errors_full, 95), np.percentile(errors_regions, 95)
    print('tags in view: %d; frames a tag waited for the band search: %s; corner error against the truth p95 '
          '(max): full search %.3f (%.3f) px, regions %.3f (%.3f) px' % (len(last_full), sorted(set(waited)),
                                                                      p95_full, max(errors_full), p95_regions,
                                                                      max(errors_regions)))
    # Corners as precise as the full search's (the region search's one-window first pass can start the
    # edge fit from other contour corners: the same precision, not the same digits).
    assert len(last_full) > 10 and p95_regions <= p95_full + 0.01 and max(errors_regions) < 0.25


def test_a_marker_found_under_two_ids_is_kept_once_as_the_tracked_one_or_not_at_all():
    square = np.array([[[0, 0], [16, 0], [16, 16], [0, 16]]], np.float32)
    corners = np.concatenate([square + 100, square + 100.1, square + 300])   # 12 and 37 at one place
    ids = np.array([12, 37, 5])
    kept_ids, kept = one_per_place(ids, corners, tracked={12, 5})
    assert kept_ids.tolist() == [12, 5] and np.array_equal(kept, corners[[0, 2]])
    assert one_per_place(ids, corners, tracked={5})[0].tolist() == [5]          # nothing says which
    assert one_per_place(ids, corners, tracked={12, 37, 5})[0].tolist() == [5]
    neighbours = np.concatenate([square + 100, square + 120])                   # two tags side by side
    assert one_per_place(np.array([1, 2]), neighbours, tracked=set())[0].tolist() == [1, 2]


def test_a_marker_the_refinement_had_to_move_far_is_detected_again_by_the_full_detector():
    tracker = MarkerTracker.from_config({'search': 'regions'})
    grey = cv2.GaussianBlur(np.full((300, 400), 200, np.uint8), (0, 0), 1)
    grey[100:140, 200:240] = cv2.resize(marker_image(tracker.detector.dictionary, 7, 6), (40, 40),
                                        interpolation=cv2.INTER_NEAREST)
    grey = cv2.GaussianBlur(grey, (0, 0), 1.0)
    ids, truth = tracker.detector.detect(grey)
    assert ids.tolist() == [7]
    frame = GreyFrame(grey)
    # A quad 4 px off (what the first thresholding window alone returns for some blurred markers),
    # which the refinement pulled back 2 px only; and one the refinement moved by a fraction of a pixel.
    found = np.array([truth[0] + 4.0, truth[0] + 0.3])
    refined = found - [[[2.0, 2.0]], [[0.3, 0.3]]]
    again = tracker._detected_again(frame, np.array([7, 7]), found, refined.copy())
    assert np.abs(again[0] - truth[0]).max() < 0.3                       # found again, where it is
    assert np.array_equal(again[1], refined[1])                            # left as it was
