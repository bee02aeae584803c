#!/usr/bin/env python3
"""Benchmark of the re-processing of a recorded experiment: wall and CPU time of `roslaunch
tycho_launchers reprocess.launch` on a summary bag of --seconds with --robots robots and the arena's
three cameras, and how far its fused poses are from the bag's.

The bag: tycho_sim.summary_bag's simulated experiment (every camera's tracker corners at 15 fps with
the trackers' noise, camera_info, two compressed images a second per camera, the calibration), made a
recorded one by re-processing it once (its fused poses, the cameras' poses and the fusion's ticks, as
an experiment records them); that bag is then re-processed as a user would, with the calibration in
force, and its poses compared with the recorded ones.

    tools/ws-env python3 tests/benchmarks/reprocess_speed.py [--seconds 600] [--robots 20]
"""
import argparse
import math
import os
import tempfile

import numpy as np

from child_cost import run_timed


def fused_poses(path):
    """{(topic, stamp ns): (x, y)} of a bag's fused poses."""
    import rosbag
    from tycho_common.bags import FUSED_TOPIC
    with rosbag.Bag(path) as bag:
        topics = [t for t in bag.get_type_and_topic_info().topics if FUSED_TOPIC.match(t)]
        return {(topic, msg.header.stamp.to_nsec()): (msg.pose.pose.position.x, msg.pose.pose.position.y)
                for topic, msg, _ in bag.read_messages(topics=topics)}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--seconds', type=float, default=600.0)
    parser.add_argument('--robots', type=int, default=20)
    args = parser.parse_args()
    from tycho_common.processes import free_port
    from tycho_sim.summary_bag import write_summary_bag
    env = dict(os.environ, ROS_MASTER_URI='http://127.0.0.1:%d' % free_port())   # roslaunch starts its own master
    with tempfile.TemporaryDirectory(prefix='tycho-reprocess-bench-') as directory:
        simulated = os.path.join(directory, 'simulated.bag')
        write_summary_bag(simulated, args.seconds, robots=args.robots, images=True)
        recorded = os.path.join(directory, 'tycho-experiment-20261220-120000-summary.bag')
        command = ['roslaunch', 'tycho_launchers', 'reprocess.launch', 'last_tag:=%d' % (args.robots - 1)]
        run_timed(command + ['bag:=' + simulated, 'output:=' + recorded], env=env)
        cost = run_timed(command + ['bag:=' + recorded], env=env)
        again = recorded[:-len('.bag')] + '-reprocessed.bag'
        before, after = fused_poses(recorded), fused_poses(again)
        common = sorted(set(before) & set(after))
        differences = np.array([math.hypot(before[k][0] - after[k][0], before[k][1] - after[k][1]) for k in common])
        print('%g s summary bag (%.0f MB, %d robots, 3 cameras at 15 fps): reprocess.launch %.1f s wall, %.1f s CPU, '
              'peak RSS %.0f MB' % (args.seconds, os.path.getsize(recorded) / 1e6, args.robots, cost.wall, cost.cpu,
                                    cost.peak_mb))
        print('  fused poses: %d recorded, %d re-fused, %d at the same stamps; largest difference %.2g mm'
              % (len(before), len(after), len(common), differences.max() * 1e3 if len(common) else float('nan')))


if __name__ == '__main__':
    main()
