#!/usr/bin/env python3
"""Every camera of an arena switched off in turn: the arena calibrated with the board as a user does
it, 20 robots moving (built-in fusion, simulated time), then each camera off for --outage simulated
seconds, one after the other with --gap seconds of every camera between. Prints, per outage, the
largest fused position error (and where and when), the RMSE, and the outputs held stale although
another camera saw the robot, and for the worst output which cameras reported that tag in the second
before it; then the RMSE with every camera on.

    tools/ws-env python3 tests/benchmarks/camera_outages.py [--arena ARENA_YAML] [--outage 30]
        [--gap 4] [--factor 0.3]
"""
import argparse
import os
import sys

import numpy as np

WORKSPACE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(WORKSPACE, 'tests'))
from ros_helpers import calibrated_sim_session, tracking_topics  # noqa: E402

ROBOTS = 20
START = 5.0         # simulated s before the first outage: tracks confirmed
SETTLE = 0.5        # s after an outage's start before its outputs are judged
STALE_VARIANCE = 1e-4


def outage_schedule(cameras, outage, gap):
    """[(camera index, start, end)]: each camera off in turn, `gap` s apart."""
    return [(index, START + index * (outage + gap), START + index * (outage + gap) + outage)
            for index in range(cameras)]


def reported_by(recorded, cameras, tag, t):
    """'camera (frames with the tag / frames)' for each camera, over the second before `t`."""
    said = []
    for name in cameras:
        frames = [f for f in recorded['/%s/tag_poses' % name] if t - 1.0 <= f.header.stamp.to_sec() <= t]
        said.append('%s %d/%d' % (name, sum(any(p.id == tag for p in f.tags) for f in frames), len(frames)))
    return ', '.join(said)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--arena', default=os.path.join(WORKSPACE, 'src', 'tycho_launchers', 'config', 'arena_5.yaml'))
    parser.add_argument('--outage', type=float, default=30.0, help='simulated s each camera is off')
    parser.add_argument('--gap', type=float, default=4.0, help='simulated s with every camera on between outages')
    parser.add_argument('--factor', type=float, default=0.3, help='real_time_factor of the simulated run')
    args = parser.parse_args()
    from tycho_common.arena import camera_names, load_arena
    from tycho_sim.evaluation import TruthTrack, fused_errors, rmse
    arena = os.path.abspath(args.arena)
    cameras = camera_names(load_arena(arena))
    schedule = outage_schedule(len(cameras), args.outage, args.gap)
    until = schedule[-1][2] + args.gap
    with calibrated_sim_session('camera_outages', arena=arena, real_time_factor=0.5) as (rospy, launches, _, calibration):
        from tycho_common.probe import SimClock, TopicRecorder
        recorder = TopicRecorder(rospy, tracking_topics(ROBOTS, cameras))
        clock = SimClock(rospy)
        launches.start('tycho_launchers', 'multi_camera.launch', camera='sim', fusion='builtin', arena=arena,
                       robot_count=ROBOTS, last_tag=ROBOTS - 1, calibration_dir=calibration, use_sim_time='true',
                       real_time_factor=args.factor, camera_outages=str([list(o) for o in schedule]))
        clock.wait_until(until, timeout=until / args.factor * 4 + 180)
        clock.stop()
        recorded = recorder.stop()
    judged = {index: [] for index, _, _ in schedule}
    every_camera, stale = [], {index: 0 for index, _, _ in schedule}
    for j in range(ROBOTS):
        messages = recorded['/epuck_%d/odometry/filtered' % j]
        track = TruthTrack(recorded['/sim/epuck_%d/ground_truth' % j])
        for message, (t, error, _) in ((m, e) for m in messages for e in fused_errors([m], track)):
            out = [index for index, start, end in schedule if start + SETTLE <= t <= end]
            if out:
                judged[out[0]].append((error, t, j))
                stale[out[0]] += message.pose.covariance[0] > STALE_VARIANCE
            elif t >= START and not any(start <= t <= end + SETTLE for _, start, end in schedule):
                every_camera.append(error)
    for index, start, end in schedule:
        errors = judged[index]
        worst = max(errors)
        x, y, _ = TruthTrack(recorded['/sim/epuck_%d/ground_truth' % worst[2]]).at(worst[1])
        print('%s off %.0f-%.0f s: max %.2f mm (tag %d at (%.2f, %.2f) m at %.1f s; seen in the second before by: %s), '
              'RMSE %.2f mm over %d outputs, %d held stale'
              % (cameras[index], start, end, worst[0] * 1e3, worst[2], x, y, worst[1],
                 reported_by(recorded, cameras, worst[2], worst[1]), rmse([e[0] for e in errors]) * 1e3,
                 len(errors), stale[index]))
    print('every camera on: RMSE %.2f mm, p95 %.2f mm over %d outputs'
          % (rmse(every_camera) * 1e3, np.percentile(every_camera, 95) * 1e3, len(every_camera)))


if __name__ == '__main__':
    main()
