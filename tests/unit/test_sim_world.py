"""Robots walk without overlapping or leaving the area; scenarios put the right tags in place; the board
is the original's."""
import math

import numpy as np
import pytest
import rospy

from tycho_sim.evaluation import TruthTrack, motion_phases, speed_steps
from tycho_sim.messages import ground_truth_message
from tycho_sim.world import EPUCK_RADIUS, MAX_ACCELERATION, MAX_SPEED, ROBOT_CLEARANCE, TAG_HEIGHT, TagTruth, \
    build_scene
from tycho_common.board import CALIBRATION_TAG_IDS, GRID_DIM


def test_random_walk_stays_inside_apart_and_below_top_speed():
    scene = build_scene('robots', (3.0, 3.0), list(range(50)), seed=2)
    dt = 1 / 15.0
    moved = 0.0
    for _ in range(900):
        before = np.array([[b.x, b.y] for b in scene.bodies])
        scene.step(dt)
        after = np.array([[b.x, b.y] for b in scene.bodies])
        assert np.all(np.abs(after) <= 1.5 - EPUCK_RADIUS + 1e-12)
        distances = np.hypot(*(after[:, None, :] - after[None, :, :]).transpose(2, 0, 1))
        np.fill_diagonal(distances, np.inf)
        assert distances.min() >= 2 * EPUCK_RADIUS + ROBOT_CLEARANCE - 1e-12
        step = np.hypot(*(after - before).T)
        assert step.max() <= MAX_SPEED * dt + 1e-12
        moved += step.sum()
    assert moved > 50 * 0.03 * 60   # they really move (≥ 3 cm/s on average)


def test_robots_stop_dead_and_start_dead():
    """Pauses are entered and left within one step, as an e-puck's are; runs change speed within the
    acceleration limit."""
    scene = build_scene('robots', (3.0, 3.0), list(range(20)), seed=5)
    dt = 1 / 15.0
    speeds = []
    for _ in range(600):
        scene.step(dt)
        speeds.append([math.hypot(b.vx, b.vy) for b in scene.bodies])
    before, after = np.array(speeds[:-1]), np.array(speeds[1:])
    stops = np.sum((before > 0.05) & (after == 0.0))
    starts = np.sum((before == 0.0) & (after > 0.05))
    assert stops >= 40 and starts >= 40, (stops, starts)
    ramps = (before > 0) & (after > 0)
    assert np.all(np.abs(after - before)[ramps] <= MAX_ACCELERATION * dt + 1e-9)


def test_motion_phases_and_dead_steps_from_the_truth():
    track = TruthTrack([ground_truth_message(TagTruth(3, 0.0, 0.0, 0.0, v, 0.0, 0.0, {}), rospy.Time.from_sec(t / 15.0))
                        for t, v in enumerate([0.1] * 15 + [0.0] * 15 + [0.1] * 15)])
    steps = speed_steps(track)
    assert [kind for _, kind in steps] == ['stop', 'start']
    assert [t for t, _ in steps] == pytest.approx([14 / 15.0, 29 / 15.0])
    stamps = [0.5, 14 / 15.0 + 0.2, 1.5, 2.0, 2.5, 2.9]
    assert motion_phases(track, stamps) == ['moving', 'stopping/starting', 'stopped', 'stopping/starting',
                                            'moving', 'moving']


def test_ground_truth_is_in_the_board_frame():
    origin = (0.1, -0.05, 0.3)
    scene = build_scene('calibration_board', (3.0, 3.0), arena_origin=origin)
    truths = {t.tag_id: t for t in scene.ground_truth([])}
    assert sorted(truths) == sorted(CALIBRATION_TAG_IDS)
    assert math.hypot(truths[38].x, truths[38].y) < 1e-12
    assert np.allclose([truths[17].x, truths[17].y], [GRID_DIM, 0.0])
    assert np.allclose([truths[23].x, truths[23].y], [0.0, GRID_DIM])
    assert all(abs(t.yaw) < 1e-12 for t in truths.values())


def test_dictionary_sheet_carries_all_fifty_tags_and_moves_slowly():
    scene = build_scene('dictionary', (3.0, 3.0))
    assert sorted(t.tag_id for t in scene.ground_truth([])) == list(range(50))
    speeds = []
    for _ in range(600):
        scene.step(1 / 15.0)
        body = scene.bodies[0]
        speeds.append(math.hypot(body.vx, body.vy))
    assert 0.02 < max(speeds) <= MAX_SPEED


def test_misread_tally_and_first_detection_delays():
    from tycho_sim.evaluation import first_detection_delays, misread_tally
    truth = {1.0: {3: (0.0, 0.0)}, 1.066667: {3: (0.001, 0.0)}}
    poses = {3: [(1.0, 0.0, 0.0), (1.066667, 0.2, 0.0)], 37: [(1.0, 0.5, 0.5)]}
    assert misread_tally(truth, poses, {3}) == (3, 1, 1)
    frames = [(1.0 + k / 15.0, ids) for k, ids in enumerate([[3], [3, 37], [3], [], [], [5], [], [5], [5]])]
    published = {3: [(1.0 + 1 / 15.0,)], 5: [(1.0 + 8 / 15.0,)], 37: []}
    # Tag 3: published from its second frame; 37 once (a misread, no appearance); 5 seen in frames 5, 7, 8.
    assert first_detection_delays(frames, published, known=0) == [1, 3]
    # Tag 3 in view from the start of the recording: no appearance.
    assert first_detection_delays(frames, published) == [3]


def test_the_board_is_the_originals_written_out():
    """Independent of tycho_common.board's own formula (the simulator and the calibrator both use it, so a
    wrong definition would pass everything else): the original's board, the nine tags written out, metres."""
    from tycho_common.board import board_tag_positions
    d = 0.15 / 2 ** 0.5
    board = {38: (0.0, 0.0), 17: (0.15, 0.0), 37: (d, d), 23: (0.0, 0.15), 31: (-d, d), 40: (-0.15, 0.0),
            22: (-d, -d), 10: (0.0, -0.15), 45: (d, -d)}
    positions = board_tag_positions()
    assert sorted(positions) == sorted(board)
    for tag, (x, y) in board.items():
        assert positions[tag] == pytest.approx((x, y), abs=1e-12), tag
    assert CALIBRATION_TAG_IDS == (38, 17, 37, 23, 31, 40, 22, 10, 45) and GRID_DIM == 0.15


def test_the_board_tour_stands_at_the_origin_then_lies_still_over_every_view():
    from tycho_sim.arena import load_layout
    from tycho_sim.world import BoardTour, tour_placements
    _, cameras = load_layout()
    origin = (0.03, -0.02, 0.05)
    placements = tour_placements(cameras, origin, np.random.default_rng(0))
    assert len(placements) == 8 * len(cameras)
    tour = BoardTour(origin, placements)
    assert tour.pose(0.0) == origin and tour.pose(BoardTour.REFERENCE_HOLD - 0.01) == origin
    still = [(start, end, a) for start, end, a, b in tour.segments if a == b]
    assert [a for _, _, a in still] == [origin] + [tuple(p) for p in placements]
    assert all(abs(end - start - BoardTour.PLACEMENT_HOLD) < 1e-9 for start, end, _ in still[1:])
    for camera, k in zip(cameras, range(0, len(placements), 8)):
        # Each camera's own places: the whole board in its view, spread over its image.
        centres = [camera.project([x, y, TAG_HEIGHT]) for x, y, _ in placements[k:k + 8]]
        for (x, y, yaw) in placements[k:k + 8]:
            scene = build_scene('calibration_board', (3.0, 3.0), arena_origin=(x, y, yaw))
            assert all(camera.sees(camera.project(scene.tag_corners_world(scene.bodies[0], layer)))
                       for layer in scene.bodies[0].tags)
        spread = np.ptp(np.array(centres), axis=0)
        assert spread[0] > 0.5 * camera.width and spread[1] > 0.4 * camera.height
    assert tour.pose(tour.period + 1.0) == tour.pose(1.0)          # and again


def test_tag_pose_offsets_pair_each_camera_pose_with_the_truth_at_its_stamp():
    from tycho_common.odometry import tag_poses_message
    from tycho_sim.evaluation import tag_pose_offsets
    truths = {rospy.Time(2): {3: (1.0, 2.0, 0.0), 4: (0.5, 0.5, 0.0)}, rospy.Time(3): {3: (1.1, 2.0, 0.0)}}
    frames = [tag_poses_message(rospy.Time(2), 'odom', [(3, 1.001, 1.998, 0.0), (9, 0.0, 0.0, 0.0)], [0.0] * 9),
              tag_poses_message(rospy.Time(3), 'odom', [(3, 1.1, 2.003, 0.0)], [0.0] * 9),
              tag_poses_message(rospy.Time(5), 'odom', [(3, 7.0, 7.0, 0.0)], [0.0] * 9)]   # no truth then
    where, off = tag_pose_offsets(frames, truths)
    assert np.allclose(where, [[1.0, 2.0], [1.1, 2.0]]) and np.allclose(off, [[0.001, -0.002], [0.0, 0.003]])
    where, off = tag_pose_offsets(frames, truths, since=2.5, until=4.0)
    assert np.allclose(off, [[0.0, 0.003]])
    assert tag_pose_offsets([], truths)[1].shape == (0, 2)
