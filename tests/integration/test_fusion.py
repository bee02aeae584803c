"""The whole system on the simulated arena with the built-in fusion: accuracy of every robot's fused
pose, also right after a robot stops dead or starts dead, and losing camera 2."""
import math

import numpy as np
import pytest

from conftest import ORIGIN_ARG
from tycho_common.probe import SimClock, TopicRecorder
from tycho_sim.evaluation import TRANSITION, TruthTrack, fused_errors, rmse, speed_steps

pytestmark = pytest.mark.integration
ROBOTS = 20
# On simulated time, waits too. Images drawn rectified: real time (the arena paces /clock at
# real_time_factor 1; that pipeline keeps 3 × 15 fps on a 2-core machine with room to spare). Through
# image_proc the same machine is nearly full at real time (tests/benchmarks/pipeline_realtime.py):
# half speed, so that a slower machine passes too.
SIM_TIME = {'rectified': {'use_sim_time': 'true', 'real_time_factor': 1.0},
            'raw': {'use_sim_time': 'true', 'real_time_factor': 0.5}}
# Per camera output of the simulator: on images drawn rectified the measurements are as good as the
# fusion can use (its own accuracy); through the Bayer mosaic, the lens and image_proc (the real chain)
# each camera's corners scatter ~8 times more (0.10 px instead of 0.012, median).
# FAR: no output of a robot a camera sees is farther than this from it (m); RMSE, P95 (m), YAW (deg).
BOUNDS = {'rectified': dict(FAR=3e-3, RMSE=0.3e-3, P95=0.45e-3, YAW=0.3),
          'raw': dict(FAR=3e-3, RMSE=0.7e-3, P95=1.0e-3, YAW=0.5)}


def record_run(ros, launch, calibration_dir, until, **args):
    """Runs multi_camera.launch camera:=sim fusion:=builtin on simulated time until `until` (simulated s
    since the start, or None: 15 s after every robot is fused); returns (recorded, tracks)."""
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import CameraInfo
    from tycho_msgs.msg import TagPoses
    topics = {'/sim/epuck_%d/ground_truth' % j: Odometry for j in range(ROBOTS)}
    topics.update({'/epuck_%d/odometry/filtered' % j: Odometry for j in range(50)})
    topics['/camera_2/camera/camera_info'] = CameraInfo
    topics.update({'/camera_%d/tag_poses' % i: TagPoses for i in range(3)})
    recorder = TopicRecorder(ros, topics)
    clock = SimClock(ros)
    launch.start('tycho_launchers', 'multi_camera.launch', camera='sim', fusion='builtin', robot_count=ROBOTS,
                 calibration_dir=calibration_dir, arena_origin=ORIGIN_ARG, **args)
    recorder.wait_until(lambda m: all(m['/epuck_%d/odometry/filtered' % j] for j in range(ROBOTS)), 90,
                        'fused output for every robot')
    end = clock.now() + 15.0 if until is None else until
    try:
        clock.wait_until(end, timeout=(end - clock.now()) / float(args['real_time_factor']) * 4 + 30)
    finally:
        clock.stop()
    recorded = recorder.stop()
    tracks = {j: TruthTrack(recorded['/sim/epuck_%d/ground_truth' % j]) for j in range(ROBOTS)}
    return recorded, tracks


def fused(recorded, j):
    return recorded['/epuck_%d/odometry/filtered' % j]


def seen_by(recorded, cameras):
    """{stamp (s, µs): IDs} of the tags that any of `cameras` reported in its image of that stamp."""
    seen = {}
    for i in cameras:
        for m in recorded['/camera_%d/tag_poses' % i]:
            seen.setdefault(round(m.header.stamp.to_sec(), 6), set()).update(t.id for t in m.tags)
    return seen


@pytest.mark.parametrize('camera_output', ['raw', 'rectified'])
def test_builtin_fusion_tracks_every_robot_through_stops_and_starts(ros, launch, request, camera_output):
    bounds = BOUNDS[camera_output]
    calibration = request.getfixturevalue('calibration_dir' if camera_output == 'raw' else 'rectified_calibration_dir')
    recorded, tracks = record_run(ros, launch, calibration, None, seed=21, camera_output=camera_output,
                                  **SIM_TIME[camera_output])
    assert all(not fused(recorded, j) for j in range(ROBOTS, 50)), 'a tag that is in no robot was reported'
    positions, yaws, steps = [], [], {'stop': [], 'start': []}
    for j in range(ROBOTS):
        errors = fused_errors(fused(recorded, j), tracks[j])
        assert len(errors) > 12 * 15, j             # one output per frame (15 fps)
        positions += [e[1] for e in errors]
        yaws += [e[2] for e in errors]
        worst = max(errors, key=lambda e: e[1])
        assert worst[1] <= bounds['FAR'], 'tag %d reported %.2f mm from its robot at %.3f s' % (
            j, worst[1] * 1e3, worst[0])
        for t, kind in speed_steps(tracks[j]):
            after = [e[1] for e in errors if t < e[0] <= t + TRANSITION]
            if after:
                steps[kind].append(max(after))
    print('fused, default preset, %s images: position RMSE %.2f mm, p95 %.2f mm, max %.2f mm; yaw RMSE %.2f deg; '
          'worst within %g s of stopping dead %.2f mm (%d stops), of starting dead %.2f mm (%d starts)'
          % (camera_output, rmse(positions) * 1e3, np.percentile(positions, 95) * 1e3, max(positions) * 1e3,
             math.degrees(rmse(yaws)), TRANSITION, max(steps['stop'], default=0) * 1e3, len(steps['stop']),
             max(steps['start'], default=0) * 1e3, len(steps['start'])))
    # Each kind happens several times in the run, and every output after one is checked above (≤ FAR).
    assert len(steps['stop']) >= 5 and len(steps['start']) >= 5, steps
    assert rmse(positions) <= bounds['RMSE']
    assert np.percentile(positions, 95) <= bounds['P95']
    assert math.degrees(rmse(yaws)) <= bounds['YAW']
    for j in range(ROBOTS):
        msg = fused(recorded, j)[-1]
        assert msg.header.frame_id == 'odom' and msg.child_frame_id == 'base_link_%d' % j


def test_losing_camera_2(ros, launch, calibration_dir):
    bounds = BOUNDS['raw']
    # Simulated seconds: camera 2 off for 10 s, back, then off for 30 s.
    recorded, tracks = record_run(ros, launch, calibration_dir, 74.0, seed=22,
                                  camera_outages='[[2,20,30],[2,40,70]]', **SIM_TIME['raw'])
    info = sorted(m.header.stamp.to_sec() for m in recorded['/camera_2/camera/camera_info'])
    gaps = [(a, b) for a, b in zip(info, info[1:]) if b - a > 1.0]
    assert len(gaps) == 2, gaps
    (off1, on1), (off2, on2) = gaps
    assert 8.0 < on1 - off1 < 13.0 and 28.0 < on2 - off2 < 33.0
    seen = seen_by(recorded, (0, 1))
    returned, stale = [], 0
    for j in range(ROBOTS):
        messages = fused(recorded, j)
        stamps = {round(m.header.stamp.to_sec(), 6) for m in messages}
        # An output at (nearly) every frame in which camera 0 or 1 saw the robot, also when a busy
        # machine delivers several frames within one tick.
        frames = [t for t, ids in seen.items() if j in ids and (off1 < t < on1 or off2 < t < on2)]
        missing = [t for t in frames if t not in stamps]
        assert len(missing) <= 0.01 * len(frames) + 1, 'tag %d: no output at %d of %d frames' % (
            j, len(missing), len(frames))
        for m in messages:
            values = [m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.orientation.z,
                      m.pose.pose.orientation.w] + list(m.pose.covariance)
            assert all(map(math.isfinite, values)), 'NaN in tag %d output' % j
        errors = fused_errors(messages, tracks[j])
        assert max(e[2] for e in errors) < math.radians(30), 'tag %d yaw flipped' % j
        variance = {m.header.stamp.to_sec(): m.pose.covariance[0] for m in messages}
        out = [e for e in errors if off1 < e[0] < on1 or off2 < e[0] < on2]
        live = [e for e in out if j in seen.get(round(e[0], 6), ())]
        held = [e for e in out if j not in seen.get(round(e[0], 6), ())]
        if live:
            worst = max(live, key=lambda e: e[1])
            assert worst[1] <= bounds['FAR'], 'tag %d: %.2f mm off at %.2f s, seen by camera 0 or 1 while camera 2 was out' % (
                j, worst[1] * 1e3, worst[0])
        # A robot that only camera 2 saw is held at its last pose, its covariance growing: never passed
        # off as seen.
        largest_live = max([variance[e[0]] for e in live], default=0.0)
        assert all(variance[e[0]] > largest_live for e in held), 'tag %d: a held pose looks live' % j
        stale += len(held)
        back = [e[1] for e in errors if on1 + 1.0 < e[0] < off2]
        assert back, j
        returned += back
        print('tag %2d: max error %.1f mm seen by camera 0 or 1 while camera 2 was out; %d outputs held; '
              'no output at %d of %d frames' % (j, max([e[1] for e in live], default=0) * 1e3, len(held),
                                                len(missing), len(frames)))
    print('%d held outputs in all; position RMSE from 1 s after the return: %.2f mm' % (stale, rmse(returned) * 1e3))
    assert rmse(returned) <= bounds['RMSE']
