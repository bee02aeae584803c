#!/usr/bin/env python3
"""A camera's board calibration refined from the robots (recalibration.launch, its height fitted too):
the simulated arena calibrated with the board as a user does it, 20 robots moving (built-in fusion,
simulated time), then --camera recalibrated from the tags the other cameras place. Prints that
camera's per-camera errors against the truth (RMSE, p95) and the fused position RMSE, before and after,
and what the recalibrator said.

Why: the board is a small target; a bias of a few hundredths of a pixel in the marker centres puts a
high camera's height a millimetre or two off (a scale error over its whole view), while the tags of
the robots spread over the view do not carry that bias into a fit.

    tools/ws-env python3 tests/benchmarks/refine_from_robots.py [--camera camera_2] [--collect 60]
        [--keep-height] [--arena ARENA_YAML] [--factor 0.5]
"""
import argparse
import os
import shutil
import sys
import time

import numpy as np

WORKSPACE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(WORKSPACE, 'tests'))
from ros_helpers import calibrated_sim_session, tracking_topics  # noqa: E402

ROBOTS = 20
WINDOW = 20.0       # simulated s measured before and after


def errors(recorded, cameras, since, until):
    """({camera: position errors m}, fused position errors m) of the poses stamped in [since, until)."""
    from tycho_sim.evaluation import STALE_SIGMA, TruthTrack, fused_errors, tag_pose_offsets, truth_by_stamp
    truth = {j: recorded['/sim/epuck_%d/ground_truth' % j] for j in range(ROBOTS)}
    table = truth_by_stamp(truth)
    per_camera = {name: np.hypot(*tag_pose_offsets(recorded['/%s/tag_poses' % name], table, since, until)[1].T)
                  for name in cameras}
    fused = [e for j in range(ROBOTS) for _, e, _ in fused_errors(
        [m for m in recorded['/epuck_%d/odometry/filtered' % j]
         if since <= m.header.stamp.to_sec() < until and m.pose.covariance[0] <= STALE_SIGMA ** 2],
        TruthTrack(truth[j]))]
    return per_camera, np.array(fused)


def report(label, per_camera, fused):
    cameras = ', '.join('%s RMSE %.2f p95 %.2f mm' % (name, np.sqrt(np.mean(e ** 2)) * 1e3, np.percentile(e, 95) * 1e3)
                        for name, e in sorted(per_camera.items()))
    print('%s: %s; fused RMSE %.2f mm, p95 %.2f mm over %d' % (label, cameras, np.sqrt(np.mean(fused ** 2)) * 1e3,
                                                              np.percentile(fused, 95) * 1e3, len(fused)))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--camera', default='camera_2')
    parser.add_argument('--collect', type=float, default=60.0, help='simulated s of robots the recalibration collects')
    parser.add_argument('--keep-height', action='store_true', help='hold the camera\'s height (as after a bump)')
    parser.add_argument('--arena', default='', help='the arena description (default: the shipped one)')
    parser.add_argument('--factor', type=float, default=0.5, help='real_time_factor of the simulated run')
    args = parser.parse_args()
    from tycho_common.arena import camera_names, load_arena
    cameras = camera_names(load_arena(args.arena or None))
    arena = {'arena': os.path.abspath(args.arena)} if args.arena else {}
    factor = args.factor
    with calibrated_sim_session('refine_from_robots', real_time_factor=factor, **arena) as (rospy, launches, home, calibration):
        from tycho_common.probe import SimClock, TopicRecorder
        work = os.path.join(home, 'refined')
        shutil.copytree(calibration, work)
        recorder = TopicRecorder(rospy, tracking_topics(ROBOTS, cameras))
        clock = SimClock(rospy)
        launches.start('tycho_launchers', 'multi_camera.launch', camera='sim', fusion='builtin', robot_count=ROBOTS,
                       last_tag=ROBOTS - 1, calibration_dir=work, use_sim_time='true', real_time_factor=factor, **arena)
        clock.wait_until(5.0 + WINDOW, timeout=(5.0 + WINDOW) / factor * 4 + 120)
        before_until = clock.now()
        recalibration = launches.start('tycho_launchers', 'recalibration.launch', camera=args.camera,
                                       calibration_dir=work, duration=args.collect,
                                       keep_height='true' if args.keep_height else 'false', **arena)
        deadline = time.time() + args.collect / factor * 4 + 120
        while recalibration.poll() is None and time.time() < deadline:
            time.sleep(1.0)
        with open(recalibration.log_path) as stream:
            said = [line for line in stream if 'recalibrator:' in line]
        refitted = clock.now() + 2.0          # the transformer reloads the file within a second
        clock.wait_until(refitted + WINDOW, timeout=(2.0 + WINDOW) / factor * 4 + 60)
        clock.stop()
        recorded = recorder.stop()
    print(''.join(said).strip())
    report('board calibration (%.0f–%.0f s)' % (5.0, before_until), *errors(recorded, cameras, 5.0, before_until))
    report('%s refined from the robots, height %s (%.0f s on)' % (args.camera, 'kept' if args.keep_height else 'fitted',
                                                                  refitted), *errors(recorded, cameras, refitted, 1e9))


if __name__ == '__main__':
    main()
