"""The cameras' consistency check: matching poses of two cameras, the pairwise fit and the per-camera
solution (tycho_monitor.consistency)."""
import math

import numpy as np
import pytest

from tycho_common.health import ERROR, OK, WARN
from tycho_monitor.consistency import (ConsistencyMonitor, Frame, PairMatcher, PairWindow, consistency_level, fit_pair,
                                       solve_cameras, worst_displacement)

# Three cameras as the shipped arena: west, east, and a higher one over the centre seeing both halves.
CENTRES = {'camera_0': (-0.75, 0.0), 'camera_1': (0.75, 0.0), 'camera_2': (0.0, 0.0)}
HALF = {'camera_0': (0.8, 0.6), 'camera_1': (0.8, 0.6), 'camera_2': (1.2, 0.8)}


def seen(camera, points):
    (cx, cy), (hx, hy) = CENTRES[camera], HALF[camera]
    return (np.abs(points[:, 0] - cx) <= hx) & (np.abs(points[:, 1] - cy) <= hy)


def displaced(points, centre, offset, rotation, scale):
    local = points - np.asarray(centre)
    return points + np.asarray(offset) + rotation * np.stack([-local[:, 1], local[:, 0]], axis=1) + scale * local


def pair_fits(errors, noise=0.3e-3, count=600, seed=0, outliers=0):
    """PairFits of every overlapping pair for cameras whose poses are off by errors[camera] =
    (offset, rotation, scale) about their centres; tags spread over the arena, `outliers` of them wrong
    by centimetres in one camera."""
    rng = np.random.default_rng(seed)
    truth = rng.uniform([-1.4, -0.7], [1.4, 0.7], size=(count, 2))
    poses = {}
    for camera in CENTRES:
        error = errors.get(camera, ((0.0, 0.0), 0.0, 0.0))
        poses[camera] = displaced(truth, CENTRES[camera], *error) + rng.normal(0, noise, truth.shape)
    poses['camera_1'][:outliers] += 0.05
    fits = []
    names = sorted(CENTRES)
    for a in names:
        for b in names:
            both = seen(a, truth) & seen(b, truth)
            if a < b and both.sum() >= 20:
                fits.append(fit_pair(a, b, (poses[a][both] + poses[b][both]) / 2, poses[a][both] - poses[b][both]))
    return fits


def test_a_bumped_camera_carries_the_whole_disagreement():
    bump = ((0.005, -0.002), math.radians(0.3), 0.0)
    result = solve_cameras(pair_fits({'camera_1': bump}, outliers=30), CENTRES)
    moved = result['camera_1']
    assert moved.offset == pytest.approx(bump[0], abs=0.1e-3)
    assert math.degrees(moved.rotation) == pytest.approx(0.3, abs=0.01)
    for camera in ('camera_0', 'camera_2'):
        assert np.hypot(*result[camera].offset) < 0.2e-3 and abs(math.degrees(result[camera].rotation)) < 0.01
    # Away from its centre the rotation adds to the offset: 0.3° at 1 m is 5.2 mm.
    (cx, cy), (hx, hy) = CENTRES['camera_1'], HALF['camera_1']
    outline = [(cx - hx, cy - hy), (cx + hx, cy - hy), (cx + hx, cy + hy), (cx - hx, cy + hy)]
    assert 0.008 < worst_displacement(moved, outline) < 0.011
    assert worst_displacement(moved, [CENTRES['camera_1']]) == pytest.approx(math.hypot(*bump[0]), abs=0.1e-3)


def test_a_camera_whose_height_is_off_shows_as_a_scale():
    result = solve_cameras(pair_fits({'camera_2': ((0.0, 0.0), 0.0, 0.002)}), CENTRES)
    assert result['camera_2'].scale == pytest.approx(0.002, abs=1e-4)
    assert abs(result['camera_0'].scale) < 1e-4 and np.hypot(*result['camera_2'].offset) < 0.1e-3


def test_agreeing_cameras_show_no_error():
    result = solve_cameras(pair_fits({}), CENTRES)
    assert all(np.hypot(*e.offset) < 0.1e-3 and abs(e.rotation) < 1e-4 for e in result.values())


def test_two_cameras_share_their_disagreement_and_a_lone_one_is_unknown():
    fits = [f for f in pair_fits({'camera_1': ((0.004, 0.0), 0.0, 0.0)})
            if {f.first, f.second} == {'camera_1', 'camera_2'}]
    result = solve_cameras(fits, CENTRES)
    assert result['camera_0'] is None
    assert result['camera_1'].offset[0] == pytest.approx(0.002, abs=0.1e-3)
    assert result['camera_2'].offset[0] == pytest.approx(-0.002, abs=0.1e-3)


def test_the_pair_fit_resists_misreads_and_leaves_out_what_it_cannot_tell():
    rng = np.random.default_rng(1)
    points = rng.uniform(-0.3, 0.3, size=(400, 2))
    differences = np.tile([0.003, -0.001], (400, 1)) + rng.normal(0, 0.3e-3, (400, 2))
    differences[:20] = [0.08, 0.02]                          # 5 % of the matches wildly wrong
    fit = fit_pair('a', 'b', points, differences)
    assert fit.offset == pytest.approx([0.003, -0.001], abs=0.1e-3)
    assert abs(fit.rotation) < 1e-3 and 0.2e-3 < fit.scatter < 0.45e-3
    close = fit_pair('a', 'b', points * 0.01, differences)   # tags within 6 mm: no rotation to see
    assert close.rotation is None and close.scale is None


def test_unsynchronised_cameras_are_compared_at_one_time():
    # A tag moving at 0.2 m/s along x; camera b's frames fall between camera a's.
    def frame(stamp, offset=0.0):
        return Frame(stamp, {7: (0.2 * stamp + offset, 0.1)})
    matcher = PairMatcher(['a', 'b'])
    found = []
    for stamp in np.arange(0.0, 1.0, 1 / 15.0):
        found += matcher.add('a', frame(stamp, 0.001))
        found += matcher.add('b', frame(stamp + 0.03))
    differences = np.concatenate([m[3] for m in found])
    assert {(m[0], m[1]) for m in found} == {('a', 'b')}
    assert len(differences) >= 2 * 14 and np.allclose(differences, [[0.001, 0.0]], atol=1e-9)
    # Frames of one camera arriving late, and synchronised ones, are each compared once.
    matcher = PairMatcher(['a', 'b'])
    found = matcher.add('a', frame(0.0)) + matcher.add('a', frame(1 / 15.0)) + matcher.add('b', frame(0.0))
    found += matcher.add('b', frame(1 / 15.0))
    assert len(found) == 2 and all(np.allclose(m[3], 0.0) for m in found)
    assert matcher.add('a', frame(0.0)) == []                # a stamp already seen: ignored


def test_the_window_forgets_old_matches():
    window = PairWindow(3.0)
    for stamp in range(10):
        window.add(float(stamp), np.zeros((5, 2)), np.ones((5, 2)) * stamp)
    points, differences = window.arrays()
    assert len(points) == 20 and differences.min() == 6.0
    assert window.arrays()[0] is points                       # joined once while nothing changes
    window.add(10.0, np.zeros((5, 2)), np.ones((5, 2)) * 10)
    assert len(window.arrays()[0]) == 20 and window.arrays()[1].min() == 7.0
    window.trim(12.5)
    assert window.arrays()[1].min() == 10.0


def test_levels_follow_the_thresholds():
    params = {'warn_mm': 2.0, 'error_mm': 10.0}
    assert consistency_level(0.001, params)[0] == OK
    assert consistency_level(0.0025, params) == (WARN, 'up to 2.5 mm off the other cameras')
    assert consistency_level(0.012, params)[0] == ERROR


def test_the_monitor_follows_frames_of_three_cameras():
    bump = ((-0.005, 0.0), math.radians(0.3), 0.0)
    monitor = ConsistencyMonitor(sorted(CENTRES), window=3.0, min_matches=100)
    for camera, (cx, cy) in CENTRES.items():
        hx, hy = HALF[camera]
        monitor.set_view(camera, [(cx - hx, cy - hy), (cx + hx, cy - hy), (cx + hx, cy + hy), (cx - hx, cy + hy)])
    rng = np.random.default_rng(3)
    tags = rng.uniform([-1.4, -0.7], [1.4, 0.7], size=(20, 2))
    for k in range(60):                     # 4 s at 15 fps, the robots moving
        tags += rng.normal(0, 0.002, tags.shape)
        for camera in sorted(CENTRES):
            poses = displaced(tags, CENTRES[camera], *(bump if camera == 'camera_1' else ((0, 0), 0, 0)))
            poses += rng.normal(0, 0.3e-3, poses.shape)
            poses[0] = np.nan
            inside = seen(camera, tags)
            monitor.add_frame(camera, k / 15.0, {j: tuple(p) for j, p in enumerate(poses) if inside[j]})
    fits, errors = monitor.estimate()
    assert {('camera_0', 'camera_2'), ('camera_1', 'camera_2')} <= {(f.first, f.second) for f in fits}
    assert errors['camera_1'].offset == pytest.approx(bump[0], abs=0.3e-3)
    assert math.degrees(errors['camera_1'].rotation) == pytest.approx(0.3, abs=0.03)
    assert errors['camera_1'].worst > 0.007 and errors['camera_0'].worst < 1e-3
    monitor.reset()
    assert monitor.estimate()[0] == []


def test_poses_that_are_not_finite_or_absurd_are_left_out():
    monitor = ConsistencyMonitor(['a', 'b'], window=3.0, min_matches=1)
    for camera in ('a', 'b'):
        monitor.set_view(camera, [(-1, -1), (1, -1), (1, 1), (-1, 1)])
    monitor.add_frame('a', 1.0, {1: (0.1, 0.2), 2: (float('nan'), 0.0), 3: (1e300, 0.0)})
    monitor.add_frame('b', 1.0, {1: (0.1, 0.2), 2: (0.0, 0.0), 3: (1e300, 0.0)})
    fits, errors = monitor.estimate()
    assert [f.count for f in fits] == [1] and all(np.isfinite(e.offset).all() for e in errors.values())


def test_a_window_read_while_matches_are_added_is_never_torn():
    # The node adds matches from its subscribers' threads while its timer reads the window: without the
    # window's lock, most reads here join points and differences of different matches.
    import sys
    import threading
    window = PairWindow(0.05)
    stop, torn = threading.Event(), []

    def add():
        stamp, k = 0.0, 0
        while not stop.is_set():
            stamp, k = stamp + 0.001, k % 7 + 1
            window.add(stamp, np.zeros((k, 2)), np.ones((k, 2)))

    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    writer = threading.Thread(target=add)
    writer.start()
    try:
        for _ in range(5000):
            points, differences = window.arrays()
            if len(points) != len(differences):
                torn.append((len(points), len(differences)))
    finally:
        stop.set()
        writer.join()
        sys.setswitchinterval(interval)
    assert not torn
