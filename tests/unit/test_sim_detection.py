"""The rendered tags are where the simulator says: OpenCV finds every one (clean preset) at its true
corners."""
import os

import cv2
import numpy as np
import pytest
import rospkg
import yaml

from tycho_sim.arena import Arena
from tycho_sim.world import MARKER_SIZE, TAG_SIZE
from tycho_common.aruco import MarkerDetector
from tycho_tracker.tracker import MarkerTracker

# The pipeline's detector settings (the tracker's defaults are the original's, which miss 16 px markers
# turned near 45°; see that file).
PIPELINE_DETECTOR = os.path.join(rospkg.RosPack().get_path('tycho_launchers'), 'config',
                                 'tracker_detector.yaml')


def whole_tag_inside(camera, marker_corners):
    centre = marker_corners.mean(axis=0)
    tag_corners = centre + (marker_corners - centre) * (TAG_SIZE / MARKER_SIZE)
    return camera.sees(tag_corners)


@pytest.mark.parametrize('seed, output, bound', [(0, 'rectified', 0.2), (1, 'rectified', 0.2), (0, 'raw', 0.7)])
def test_clean_preset_every_visible_tag_detected_at_its_true_corners(seed, output, bound):
    """Also through a lens and a Bayer mosaic, rectified as image_proc does it."""
    arena = Arena(scenario='robots', robot_ids=range(50), seed=seed, realism='clean', camera_output=output)
    with open(PIPELINE_DETECTOR) as stream:
        tracker = MarkerTracker.from_config(dict(yaml.safe_load(stream), search='full'))   # each frame on its own
    checked, missed = 0, []
    for _ in range(2):
        arena.step(1.1)
        frames, truths = arena.render(), arena.ground_truth()
        for camera, grey in zip(arena.cameras, arena.tracked_images(frames)):
            ids, corners = tracker.markers(grey)
            found = dict(zip(ids.tolist(), corners))
            assert set(found) <= {t.tag_id for t in truths}
            for truth in truths:
                true_corners = truth.corners.get(camera.name)
                if true_corners is None or not whole_tag_inside(camera, true_corners):
                    continue
                if truth.tag_id not in found:
                    missed.append((camera.name, truth.tag_id))
                    continue
                error = np.hypot(*(found[truth.tag_id] - true_corners).T)
                assert error.max() < bound, (camera.name, truth.tag_id, error)
                checked += 1
    assert checked > 150
    # Rectified, every one; through the lens and the mosaic, the odd 15 px marker turned near 45° where a
    # tilted camera sees the arena farthest away may be lost.
    assert len(missed) <= (0 if output == 'rectified' else 0.01 * checked), missed


def test_default_preset_misses_some_tags_but_finds_most():
    arena = Arena(scenario='robots', robot_ids=range(20), seed=3, realism='default')
    detector = MarkerDetector()
    visible = detected = 0
    for _ in range(5):
        arena.step(0.7)
        frames, truths = arena.render(), arena.ground_truth()
        for camera, frame in zip(arena.cameras, arena.tracked_images(frames)):
            ids, _ = detector.detect(frame)
            seen = {t.tag_id for t in truths if camera.name in t.corners}
            visible += len(seen)
            detected += len(seen & set(ids.tolist()))
    assert 0.5 < detected / float(visible) < 1.0


def test_same_seed_same_frames():
    a, b = (Arena(robot_ids=range(5), seed=4) for _ in range(2))
    for arena in (a, b):
        arena.step(0.5)
    for fa, fb in zip(a.render(), b.render()):
        assert np.array_equal(fa, fb)


def test_a_frame_is_the_same_whatever_was_rendered_before():
    """The noise is keyed to (seed, camera, frame): a camera that starts being watched late (the node
    renders only for subscribers) shows the frames it would have shown anyway."""
    arena = Arena(robot_ids=range(5), seed=4)
    renderer = arena.renderers[1]
    watched_late = renderer.render(arena.scene, 7)
    for k in range(7):
        renderer.render(arena.scene, k)
    assert np.array_equal(renderer.render(arena.scene, 7), watched_late)
    assert not np.array_equal(renderer.render(arena.scene, 8), watched_late)


def test_misreads_on_purpose_show_in_one_camera_only():
    from tycho_sim.misreads import decoys, misread_rng
    arena = Arena(scenario='robots', robot_ids=range(10), seed=3, realism='clean', camera_output='rectified')
    with open(PIPELINE_DETECTOR) as stream:
        tracker = MarkerTracker.from_config(dict(yaml.safe_load(stream), search='full'))   # each frame on its own
    camera, renderer = arena.cameras[2], arena.renderers[2]
    truths = {t.tag_id: t for t in arena.ground_truth()}

    def detections(extra):
        ids, corners = tracker.markers(cv2.cvtColor(renderer.render(arena.scene, 0, extra), cv2.COLOR_BGR2GRAY))
        return {int(i): c.mean(axis=0) for i, c in zip(ids, corners)}
    plain = detections([])
    assert set(plain) == set(range(10))
    (wrong,) = decoys(arena.scene, camera, misread_rng(0, 2, 5), wrong_id_rate=1.0, far_jump_rate=0.0)
    seen = detections([wrong])
    (covered,) = set(plain) - set(seen)                      # a robot's tag now reads as another ID
    (new_id,) = set(seen) - set(plain) or {wrong.tags[0].tag_id}
    assert new_id == wrong.tags[0].tag_id != covered
    assert np.hypot(*(seen[new_id] - plain[covered])) < 1.0
    (far,) = decoys(arena.scene, camera, misread_rng(0, 2, 6), wrong_id_rate=0.0, far_jump_rate=1.0)
    tag_id = far.tags[0].tag_id
    ids, corners = tracker.markers(cv2.cvtColor(renderer.render(arena.scene, 0, [far]), cv2.COLOR_BGR2GRAY))
    assert ids.tolist().count(tag_id) == 2                   # the robot's own tag, and its copy far away
    assert truths[tag_id].tag_id == tag_id
    assert decoys(arena.scene, camera, misread_rng(0, 2, 7), 0.0, 0.0) == []
    assert [b.x for b in decoys(arena.scene, camera, misread_rng(0, 2, 6), 0.0, 1.0)] == [far.x]   # seeded
