"""Bumped and drifting cameras in the simulator: the schedule, the moved camera, and what it films."""
import numpy as np
import pytest

from tycho_sim.arena import Arena, load_layout
from tycho_sim.bumps import Bump, bumps_from_values, bumps_problem, camera_offset
from tycho_sim.world import TAG_HEIGHT


def test_the_parameter_is_checked():
    assert bumps_problem([]) is None
    assert bumps_problem([[1, 30, 0.005, 0, 0, 0.0052, 0, 0, 0], [0, 0, 0, 0, 0.003, 0, 0, 0, 180]]) is None
    for wrong in ([[1, 30, 0.005]], [[1.0, 30, 0, 0, 0, 0, 0, 0, 0]], [[-1, 30, 0, 0, 0, 0, 0, 0, 0]],
                  [[1, 30, 2.0, 0, 0, 0, 0, 0, 0]], [[1, 30, 0, 0, 0, 1.0, 0, 0, 0]], [[1, 30, 0, 0, 0, 0, 0, 0, -1]],
                  [[1, float('nan'), 0, 0, 0, 0, 0, 0, 0]], [[True, 30, 0, 0, 0, 0, 0, 0, 0]], ['camera_1']):
        assert 'camera index, start s' in bumps_problem(wrong), wrong


def test_a_bump_at_once_and_a_drift_add_up():
    bumps = bumps_from_values([[1, 30, 0.005, 0, 0, 0.0052, 0, 0, 0], [1, 60, 0, 0.001, 0, 0, 0, 0, 60]])
    assert bumps[0] == Bump(1, 30.0, (0.005, 0.0, 0.0, 0.0052, 0.0, 0.0), 0.0)
    assert not camera_offset(bumps, 1, 29.9).any() and not camera_offset(bumps, 0, 100).any()
    assert camera_offset(bumps, 1, 30.0).tolist() == [0.005, 0, 0, 0.0052, 0, 0]
    assert camera_offset(bumps, 1, 90.0)[1] == pytest.approx(0.0005)
    assert camera_offset(bumps, 1, 500.0)[1] == pytest.approx(0.001)


def test_a_moved_camera_sees_the_arena_shifted():
    camera = load_layout()[1][1]
    point = np.array([0.8, 0.1, TAG_HEIGHT])
    moved = camera.moved((0.005, 0.0, 0.0, 0.0, 0.0, 0.0))
    assert moved.name == camera.name and moved.info is camera.info
    assert moved.position.tolist() == pytest.approx((camera.position + (0.005, 0, 0)).tolist())
    # The camera 5 mm along +x: the point appears where a point 5 mm along −x did.
    assert moved.project(point) == pytest.approx(camera.project(point - (0.005, 0, 0)), abs=1e-9)
    turned = camera.moved((0, 0, 0, 0.0, 0.0052, 0.0))
    assert np.linalg.norm(turned.project(point) - camera.project(point)) > 5.0    # 0.3° at 2.4 m: ~6 px


def test_the_arena_films_a_bumped_camera_from_where_it_is_bumped_to():
    arena = Arena(scenario='static', robot_ids=[0, 1, 2], seed=1, camera_output='rectified',
                  bumps=bumps_from_values([[1, 0.5, 0.005, 0, 0, 0, 0, 0, 0], [2, 0.0, 0, 0, -0.002, 0, 0, 0, 10.0]]))
    before = [t.corners.get('camera_1') for t in arena.ground_truth()]
    first = arena.render()[1]
    arena.step(0.4)
    assert arena.cameras[1] is arena.mounted[1]
    arena.step(0.2)                                        # past camera 1's bump
    assert arena.cameras[1].position[0] == pytest.approx(arena.mounted[1].position[0] + 0.005)
    assert arena.renderers[1].camera is arena.cameras[1] and arena.cameras[0] is arena.mounted[0]
    after = [t.corners.get('camera_1') for t in arena.ground_truth()]
    shifts = [np.linalg.norm(np.mean(a, axis=0) - np.mean(b, axis=0)) for a, b in zip(after, before)
              if a is not None and b is not None]
    assert shifts and all(2.0 < s < 3.2 for s in shifts)   # 5 mm at ~1.98 mm per pixel
    assert not np.array_equal(arena.render()[1], first)
    # Camera 2 drifts down 2 mm over 10 s: 0.6 mm by 3 s, in steps of 0.02 mm at most.
    arena.step(2.4)
    assert arena.cameras[2].position[2] == pytest.approx(arena.mounted[2].position[2] - 0.0006, abs=2e-5)
