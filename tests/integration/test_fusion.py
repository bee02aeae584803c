"""The whole system on the simulated arena with the built-in fusion: accuracy of every robot's fused
pose, and losing camera 2."""
import math

import numpy as np
import pytest

from conftest import ORIGIN_ARG
from tycho_common.probe import SimClock, TopicRecorder
from tycho_sim.evaluation import TruthTrack, fused_errors, rmse

pytestmark = pytest.mark.integration
ROBOTS = 20
# Real time on simulated time: the arena paces /clock at real_time_factor 1, the whole pipeline keeps
# 3 × 15 fps on a 2-core machine (tests/benchmarks/pipeline_realtime.py); waits are in simulated time.
REAL_TIME = {'use_sim_time': 'true', 'real_time_factor': 1.0}


def record_run(ros, launch, calibration_dir, until, **args):
    """Runs multi_camera.launch camera:=sim fusion:=builtin on simulated time until `until` (simulated s
    since the start, or None: 15 s after every robot is fused); returns (recorded, tracks)."""
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import CameraInfo
    topics = {'/sim/epuck_%d/ground_truth' % j: Odometry for j in range(ROBOTS)}
    topics.update({'/epuck_%d/odometry/filtered' % j: Odometry for j in range(50)})
    topics['/camera_2/camera/camera_info'] = CameraInfo
    recorder = TopicRecorder(ros, topics)
    clock = SimClock(ros)
    launch.start('tycho_launchers', 'multi_camera.launch', camera='sim', fusion='builtin', robot_count=ROBOTS,
                 calibration_dir=calibration_dir, arena_origin=ORIGIN_ARG, **args)
    recorder.wait_until(lambda m: all(m['/epuck_%d/odometry/filtered' % j] for j in range(ROBOTS)), 90,
                        'fused output for every robot')
    end = clock.now() + 15.0 if until is None else until
    try:
        clock.wait_until(end, timeout=(end - clock.now()) / REAL_TIME['real_time_factor'] * 4 + 30)
    finally:
        clock.stop()
    recorded = recorder.stop()
    tracks = {j: TruthTrack(recorded['/sim/epuck_%d/ground_truth' % j]) for j in range(ROBOTS)}
    return recorded, tracks


def fused(recorded, j):
    return recorded['/epuck_%d/odometry/filtered' % j]


def test_builtin_fusion_tracks_every_robot(ros, launch, calibration_dir):
    recorded, tracks = record_run(ros, launch, calibration_dir, None, seed=21, **REAL_TIME)
    assert all(not fused(recorded, j) for j in range(ROBOTS, 50)), 'a tag that is in no robot was reported'
    positions, yaws = [], []
    for j in range(ROBOTS):
        errors = fused_errors(fused(recorded, j), tracks[j])
        assert len(errors) > 12 * 15, j             # one output per frame (15 fps)
        positions += [e[1] for e in errors]
        yaws += [e[2] for e in errors]
        assert max(e[1] for e in errors) < 0.05, 'tag %d reported %.3f m from its robot' % (j, max(e[1] for e in errors))
    print('fused, default preset: position RMSE %.2f mm, p95 %.2f mm, max %.2f mm; yaw RMSE %.2f deg'
          % (rmse(positions) * 1e3, np.percentile(positions, 95) * 1e3, max(positions) * 1e3,
             math.degrees(rmse(yaws))))
    assert rmse(positions) <= 3e-3
    assert math.degrees(rmse(yaws)) <= 1.0
    for j in range(ROBOTS):
        msg = fused(recorded, j)[-1]
        assert msg.header.frame_id == 'odom' and msg.child_frame_id == 'base_link_%d' % j


def test_losing_camera_2(ros, launch, calibration_dir):
    # Simulated seconds: camera 2 off for 10 s, back, then off for 20 s.
    recorded, tracks = record_run(ros, launch, calibration_dir, 64.0, seed=22,
                                  camera_outages='[[2,20,30],[2,40,60]]', **REAL_TIME)
    info = sorted(m.header.stamp.to_sec() for m in recorded['/camera_2/camera/camera_info'])
    gaps = [(a, b) for a, b in zip(info, info[1:]) if b - a > 1.0]
    assert len(gaps) == 2, gaps
    (off1, on1), (off2, _) = gaps
    assert 8.0 < on1 - off1 < 13.0
    returned = []
    for j in range(ROBOTS):
        messages = fused(recorded, j)
        stamps = np.array([m.header.stamp.to_sec() for m in messages])
        during = stamps[(stamps > off1) & (stamps < on1)]
        # One output per 15 fps frame; one frame may be missing.
        assert len(during) and np.max(np.diff(np.concatenate([[off1], during, [on1]]))) <= 2 / 15.0 + 1e-6, j
        for m in messages:
            values = [m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.orientation.z,
                      m.pose.pose.orientation.w] + list(m.pose.covariance)
            assert all(map(math.isfinite, values)), 'NaN in tag %d output' % j
        errors = fused_errors(messages, tracks[j])
        assert max(e[2] for e in errors) < math.radians(30), 'tag %d yaw flipped' % j
        outage = [e[1] for e in errors if off1 < e[0] < on1]
        assert max(outage) < 0.05, 'tag %d: %.3f m off while camera 2 was out' % (j, max(outage))
        back = [e[1] for e in errors if on1 + 1.0 < e[0] < off2]
        assert back, j
        returned += back
        long_outage = [e[1] for e in errors if off2 + 1.0 < e[0] < off2 + 20.0]
        assert long_outage and max(long_outage) < 0.05, 'tag %d: %.3f m off in the 20 s outage' % (j, max(long_outage))
        print('tag %2d: max error %.1f mm in the 10 s outage, %.1f mm in the 20 s one' % (
            j, max(outage) * 1e3, max(long_outage) * 1e3))
    # From 1 s after camera 2's return, the error is back to the normal level (RMSE ≤ 3 mm, as above).
    print('position RMSE from 1 s after the return: %.2f mm' % (rmse(returned) * 1e3))
    assert rmse(returned) <= 3e-3
