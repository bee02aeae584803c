"""A tag that detection misses, found where it should be by its printed pattern: on the simulated
five-camera arena's centre camera (15 px markers), and never where there is no such marker."""
import os

import cv2
import numpy as np
import rospkg
import yaml

from test_edges import rotated_marker
from tycho_sim.arena import Arena
from tycho_sim.lens import Rectifier
from tycho_sim.world import DEFAULT_BOARD_POSE
from tycho_tracker.patterns import MarkerPatterns
from tycho_tracker.tracker import MarkerTracker

CONFIG = os.path.join(rospkg.RosPack().get_path('tycho_launchers'), 'config')


def test_a_marker_matches_its_own_pattern_only():
    grey, corners = rotated_marker(45, side=15.0)            # marker 5 of DICT_4X4_50
    grey = cv2.GaussianBlur(grey, (0, 0), 0.8)
    patterns = MarkerPatterns('DICT_4X4_50')
    assert patterns.matches(grey, corners[None], [5]).tolist() == [True]
    assert not patterns.matches(grey, np.repeat(corners[None], 49, axis=0), [i for i in range(50) if i != 5]).any()
    turned = np.roll(corners, 1, axis=0)                      # the right marker, the wrong way round
    shifted = corners + (corners[1] - corners[0])             # a side away
    assert patterns.matches(grey, np.stack([turned, shifted]), [5, 5]).tolist() == [False, False]
    assert not patterns.matches(np.full_like(grey, 200), corners[None], [5]).any()
    assert not patterns.matches(grey, np.full((1, 4, 2), np.nan), [5]).any()
    assert not patterns.matches(grey, corners[None], [50]).any()     # not an ID of the dictionary


def test_a_tag_that_is_gone_is_not_found_again():
    grey, corners = rotated_marker(10, side=20.0)
    tracker = MarkerTracker.from_config({'edge_refinement': True, 'verify_missed': True})
    ids, _ = tracker.markers(grey, 0.0)
    assert ids.tolist() == [5]
    ids, _ = tracker.markers(np.full_like(grey, 255), 1 / 15.0)
    assert ids.tolist() == []


def test_the_centre_camera_finds_the_small_tags_it_could_not_read():
    with open(os.path.join(CONFIG, 'tracker_detector.yaml')) as stream:
        config = yaml.safe_load(stream)
    arena = Arena(robot_ids=range(20), seed=0, arena_file=os.path.join(CONFIG, 'arena_5.yaml'),
                  arena_origin=DEFAULT_BOARD_POSE)
    camera, renderer = arena.cameras[0], arena.renderers[0]
    while arena.time < 88.0:           # tag 8, turned near 45° at the view's edge, is missed most of the time
        arena.step(1 / 15.0)
    rectifier = Rectifier(camera.info)
    trackers = {verify: MarkerTracker.from_config(dict(config, verify_missed=verify)) for verify in (False, True)}
    found = {verify: 0 for verify in trackers}
    others = {verify: 0 for verify in trackers}        # IDs of no robot: the simulator's drawn misreads
    in_view = 0
    for _ in range(45):
        arena.step(1 / 15.0)
        grey = rectifier.mono(renderer.render(arena.scene, arena.frame))
        truth = {t.tag_id: t.corners[camera.name] for t in arena.ground_truth() if camera.name in t.corners}
        in_view += len(truth)
        for verify, tracker in trackers.items():
            ids, corners = tracker.markers(grey, arena.time)
            for tag_id, quad in zip(ids.tolist(), corners):
                if tag_id not in truth:
                    others[verify] += 1
                    continue
                assert np.abs(quad - truth[tag_id]).max() < 1.5, (verify, tag_id)
                found[verify] += 1
    print('found %d (detection alone) and %d (with verify_missed) of %d' % (found[False], found[True], in_view))
    assert found[False] < 0.9 * in_view
    assert in_view - found[True] < 0.5 * (in_view - found[False])     # 55 against 138 missed here
    assert others[True] == others[False]


def test_a_marker_is_shifted_onto_its_pattern():
    patterns = MarkerPatterns('DICT_4X4_50')
    for angle, offset in ((0, (0.3, -0.25)), (30, (-0.2, 0.1)), (45, (0.15, 0.35))):
        grey, truth = rotated_marker(angle, side=16.0)
        grey = cv2.GaussianBlur(grey, (0, 0), 0.9)
        start = truth + offset
        fitted = patterns.centres_fitted(grey, start[None], [5])[0]
        assert np.hypot(*(fitted.mean(axis=0) - truth.mean(axis=0))) < 0.02, (angle, fitted.mean(axis=0) - truth.mean(axis=0))
        moved = fitted - start
        assert np.abs(moved - moved[0]).max() < 1e-9          # shifted, not reshaped


def test_a_marker_the_fit_cannot_trust_keeps_its_corners():
    patterns = MarkerPatterns('DICT_4X4_50')
    grey, truth = rotated_marker(20, side=16.0)
    grey = cv2.GaussianBlur(grey, (0, 0), 0.9)
    quads = np.stack([truth + 0.2, truth + 0.2, truth + (1.5, 0.0), np.full((4, 2), np.nan),
                      np.repeat(truth[:1], 4, axis=0), np.linspace(truth[0], truth[2], 4)])
    # Another ID; none; too far off; no quad; a point; a line.
    with np.errstate(all='raise'):
        kept = patterns.centres_fitted(grey, quads, [7, 50, 5, 5, 5, 5])
    assert np.array_equal(kept, quads, equal_nan=True)
    flat = np.full_like(grey, 200)
    assert np.array_equal(patterns.centres_fitted(flat, truth[None] + 0.2, [5]), truth[None] + 0.2)
    assert patterns.centres_fitted(grey, np.zeros((0, 4, 2)), []).shape == (0, 4, 2)


def test_the_high_camera_finds_centres_three_times_closer():
    with open(os.path.join(CONFIG, 'tracker_detector.yaml')) as stream:
        config = dict(yaml.safe_load(stream), search='full')
    arena = Arena(robot_ids=range(30), seed=2, arena_origin=DEFAULT_BOARD_POSE)    # raw Bayer, lens, default realism
    camera = arena.cameras[2]                                                       # 15 px markers
    rectifier = Rectifier(camera.info)
    trackers = {fit: MarkerTracker.from_config(dict(config, fit_centres=fit)) for fit in (False, True)}
    errors = {fit: [] for fit in trackers}
    for _ in range(4):
        arena.step(0.4)
        grey = rectifier.mono(arena.renderers[2].render(arena.scene, arena.frame))
        truth = {t.tag_id: np.asarray(t.corners[camera.name]) for t in arena.ground_truth() if camera.name in t.corners}
        for fit, tracker in trackers.items():
            ids, corners = tracker.markers(grey)
            errors[fit] += [np.hypot(*(quad.mean(axis=0) - truth[i].mean(axis=0))) for i, quad in zip(ids.tolist(), corners)
                            if i in truth]
    rms = {fit: float(np.sqrt(np.mean(np.square(e)))) for fit, e in errors.items()}
    print('centre error RMS: edges alone %.4f px, fitted to the pattern %.4f px (%d markers)'
          % (rms[False], rms[True], len(errors[True])))
    assert len(errors[True]) >= len(errors[False]) > 80
    assert rms[True] < 0.04 and rms[True] < 0.5 * rms[False]
