"""The tracker's region search (tycho_tracker.regions): boxes, bands, and on simulated frames the same
detections as the full-frame search, new tags within the stated bound, lost tags found again."""
import cv2
import numpy as np
import yaml

from tycho_sim.arena import Arena
from tycho_tracker.regions import RegionSearch, merged
from tycho_tracker.tracker import MarkerTracker

PIPELINE_DETECTOR = __import__('os').path.join(
    __import__('rospkg').RosPack().get_path('tycho_launchers'), 'config', 'tracker_detector.yaml')
BANDS = 4


def test_boxes_merge_when_they_overlap_or_touch():
    assert merged([(0, 0, 10, 10), (10, 5, 20, 8), (30, 30, 40, 40)]) == [(0, 0, 20, 10), (30, 30, 40, 40)]
    assert merged([(5, 5, 6, 6), (0, 0, 0, 9)]) == [(5, 5, 6, 6)]                    # an empty box is dropped
    assert merged([(0, 0, 4, 4), (8, 8, 12, 12), (3, 3, 9, 9)]) == [(0, 0, 12, 12)]  # chains merge


def test_bands_cover_the_image_and_a_tag_is_followed_where_it_goes():
    search = RegionSearch(bands=BANDS, margin=10, overlap=64)
    rows = np.zeros(1220, bool)
    for k in range(BANDS):
        (box,) = search.boxes(k / 15.0, 1620, 1220)
        assert box[0] == 0 and box[2] == 1620
        rows[box[1]:box[3]] = True
        search.update(k / 15.0, np.zeros(0, np.int64), np.zeros((0, 4, 2)))
    assert rows.all()
    square = np.array([[100, 900], [120, 900], [120, 920], [100, 920]], float)
    search.update(0.3, np.array([5]), square[None])
    search.update(0.4, np.array([5]), square[None] + (10, 0))            # 100 px/s to the right
    # At 0.5 s it is predicted at x 120 … 140: a box holds that with the margin (the band may hold it too).
    search.frame = 1                                                      # band 1 (rows 241 … 642): away
    assert any(b[0] <= 100 and b[2] >= 150 and b[1] <= 890 and b[3] >= 930 and b[1] > 642
               for b in search.boxes(0.5, 1620, 1220))
    search.update(1.0, np.zeros(0, np.int64), np.zeros((0, 4, 2)))          # unseen for 0.6 s: forgotten
    search.frame = 1
    assert search.boxes(1.1, 1620, 1220) == [search.band(1)]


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
    arena = Arena(robot_ids=range(20), seed=6, realism='clean')
    full, regions = trackers()
    renderer = arena.renderers[0]                 # camera 0 sees half the arena: robots enter and leave it
    episode, last_full, waited, largest_shift, moved, found_again = {}, {}, [], 0.0, None, False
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
            assert k - episode[tag] < BANDS, 'tag %d missed %d frames after it came into view' % (tag, k - episode[tag])
        found_again = found_again or (moved in seen_regions and k >= 66)
        for tag, quad in zip(ids_regions.tolist(), corners_regions):
            other = corners_full[ids_full.tolist().index(tag)]
            largest_shift = max(largest_shift, float(np.abs(quad - other).max()))
    assert moved is not None and found_again, 'the robot put back elsewhere was found again'
    print('tags in view: %d; frames a tag waited for the band search: %s; largest corner difference %.4f px'
          % (len(last_full), sorted(set(waited)), largest_shift))
    assert largest_shift < 0.05 and len(last_full) > 10
