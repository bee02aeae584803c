"""A camera whose mount sags (the simulator's camera_bumps with a ramp): the consistency monitor
notices the drift before it reaches 3 mm; knocked by centimetres it is ERROR, and the built-in fusion
leaves it out while the robots the other cameras see stay where they are."""
import math

import numpy as np
import pytest

from conftest import ORIGIN_ARG
from tycho_common.probe import SimClock, TopicRecorder
from tycho_sim.evaluation import TruthTrack, fused_errors

pytestmark = pytest.mark.integration
ROBOTS = 20
# Camera 0 slides along x at 6 mm a minute (the goal: noticed before 3 mm at 1 mm a minute; faster is
# harder, the 3 s window lagging behind), then is knocked by 3 cm.
DRIFT_AT, DRIFT_RATE, DRIFT_FOR = 8.0, 0.1e-3, 40.0
KNOCK_AT, KNOCK = 50.0, 0.03
END = 60.0
NOTICED_BY = 3e-3
BOUND = 5e-3      # m: the fused poses of the robots the other cameras see, once the knocked camera is left out


def statuses(msg):
    """(stamp, [(node, hardware id, level, message, values)]) of a DiagnosticArray."""
    return msg.header.stamp.to_sec(), [(s.name.split(':')[0].strip('/'), s.hardware_id, s.level, s.message,
                                        {kv.key: kv.value for kv in s.values}) for s in msg.status]


def test_a_drifting_camera_is_noticed_and_a_knocked_one_left_out(ros, launch, calibration_dir):
    from diagnostic_msgs.msg import DiagnosticArray
    from nav_msgs.msg import Odometry
    from tycho_msgs.msg import TagPoses
    topics = {'/sim/epuck_%d/ground_truth' % j: Odometry for j in range(ROBOTS)}
    topics.update({'/epuck_%d/odometry/filtered' % j: Odometry for j in range(ROBOTS)})
    topics.update({'/camera_%d/tag_poses' % i: TagPoses for i in (1, 2)})
    recorder = TopicRecorder(ros, topics)
    reports = TopicRecorder(ros, {'/diagnostics': DiagnosticArray}, keep=statuses)
    clock = SimClock(ros)
    bumps = '[[0,%g,%g,0,0,0,0,0,%g],[0,%g,%g,0,0,0,0,0,0]]' % (DRIFT_AT, DRIFT_RATE * DRIFT_FOR, DRIFT_FOR,
                                                              KNOCK_AT, KNOCK)
    launch.start('tycho_launchers', 'multi_camera.launch', camera='sim', fusion='builtin', robot_count=ROBOTS,
                 last_tag=ROBOTS - 1, calibration_dir=calibration_dir, arena_origin=ORIGIN_ARG, use_sim_time='true',
                 real_time_factor=0.5, camera_bumps=bumps)
    try:
        clock.wait_until(END, timeout=END / 0.5 * 4 + 60)
    finally:
        clock.stop()
    recorded, reported = recorder.stop(), reports.stop()['/diagnostics']
    camera_0 = [(t, level, values) for t, found in reported for node, hw, level, _, values in found
                if node == 'consistency' and hw == 'camera_0']
    fusion = [(t, level, values) for t, found in reported for node, hw, level, _, values in found if hw == 'fusion']

    assert all(level == 0 for t, level, _ in camera_0 if t < DRIFT_AT), camera_0
    quiet = [float(values['largest (mm)']) for t, _, values in camera_0 if t < DRIFT_AT and 'largest (mm)' in values]
    print('camera 0 before the drift: up to %.2f mm off the other cameras' % max(quiet))
    warned = min(t for t, level, _ in camera_0 if level >= 1)
    drifted = min(DRIFT_FOR, max(0.0, warned - DRIFT_AT)) * DRIFT_RATE
    errored = min(t for t, level, _ in camera_0 if level == 2)
    left_out = min(t for t, _, values in fusion if values.get('cameras left out') == 'camera_0')
    print('camera 0 drifting from %.0f s at %.1f mm/min: WARN at %.1f s, %.2f mm into the drift; knocked %.0f mm at '
          '%.0f s: ERROR at %.1f s, left out by the fusion at %.1f s' % (DRIFT_AT, DRIFT_RATE * 6e4, warned, drifted * 1e3,
                                                                      KNOCK * 1e3, KNOCK_AT, errored, left_out))
    assert drifted < NOTICED_BY
    assert KNOCK_AT <= errored <= KNOCK_AT + 6.0 and left_out <= errored + 2.0

    # Left out, camera 0 moves no fused pose: a robot camera 1 or 2 saw at an image's time is where it is
    # — unless the fusion says it does not know: a robot only camera 0 saw is stale once camera 0 is
    # left out, and published where it was last seen with a growing covariance; at a tick on an image's
    # time (a slow machine holds /clock there while it renders) that pose precedes the image's.
    seen = {}
    for i in (1, 2):
        for frame in recorded['/camera_%d/tag_poses' % i]:
            seen.setdefault(round(frame.header.stamp.to_sec(), 6), set()).update(t.id for t in frame.tags)
    off, worst, unsure = [], [], 0
    for j in range(ROBOTS):
        outputs = recorded['/epuck_%d/odometry/filtered' % j]
        stated = {round(m.header.stamp.to_sec(), 6): math.sqrt(max(m.pose.covariance[0], m.pose.covariance[7]))
                  for m in outputs}
        for t, error, _ in fused_errors(outputs, TruthTrack(recorded['/sim/epuck_%d/ground_truth' % j])):
            if t > left_out + 1.0 and j in seen.get(round(t, 6), ()):
                if stated[round(t, 6)] > BOUND:
                    unsure += 1
                    continue
                off.append(error)
                worst.append((error, j, t))
    print('fused poses of robots cameras 1 and 2 saw, once camera 0 was left out: RMSE %.2f mm, max %.2f mm over %d '
          '(%d more stated with a standard deviation above %.0f mm); the worst (m, tag, s): %s'
          % (math.sqrt(np.mean(np.square(off))) * 1e3, max(off) * 1e3, len(off), unsure, BOUND * 1e3,
             sorted(worst)[-3:]))
    assert len(off) > 500 and max(off) < BOUND
