#!/usr/bin/env python3
"""Benchmark of the trajectory export: wall and CPU time of `rosrun tycho_recorder export` on one
summary bag of --seconds, written with the rosbag API as an experiment records it (20 robots fused at
30 Hz; 3 cameras at 15 fps, each seeing 10 of the robots, with their frames and 2 compressed images a
second of 60 kB), for CSV and Parquet.

    tools/ws-env python3 tests/benchmarks/export_speed.py [--seconds 600] [--robots 20]
"""
import argparse
import os
import tempfile

import numpy as np

from child_cost import run_timed


def write_bag(path, seconds, robots):
    import rosbag
    import rospy
    from sensor_msgs.msg import CompressedImage
    from std_msgs.msg import UInt32MultiArray
    from tycho_common.odometry import planar_odometry
    rng = np.random.default_rng(5)
    covariance = [1e-7 if i in (0, 7, 35) else 0.0 for i in range(36)]
    image = CompressedImage(format='bgr8; jpeg compressed bgr8', data=bytes(rng.integers(0, 256, 60000, np.uint8)))
    start = rospy.Time(1800000000)
    with rosbag.Bag(path, 'w') as bag:
        for n in range(int(seconds * 30)):
            stamp = start + rospy.Duration(n / 30.0)
            for j in range(robots):
                x, y = 0.8 * np.cos(n / 900.0 + j), 0.8 * np.sin(n / 900.0 + j)
                bag.write('/epuck_%d/odometry/filtered' % j,
                          planar_odometry(stamp, 'odom', 'base_link_%d' % j, x, y, n / 900.0 + j, covariance), stamp)
                if n % 2 == 0:
                    camera = '/camera_%d' % (j % 3)
                    bag.write('%s/epuck_%d/odom' % (camera, j),
                              planar_odometry(stamp, 'odom', 'base_link', x, y, 0.0, covariance), stamp)
            if n % 2 == 0:
                for i in range(3):
                    bag.write('/camera_%d/tracker/positions_stamped' % i, UInt32MultiArray(data=[stamp.secs, stamp.nsecs]),
                              stamp)
            if n % 15 == 0:
                for i in range(3):
                    image.header.stamp = stamp
                    bag.write('/camera_%d/camera/image_rect_color/compressed' % i, image, stamp)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--seconds', type=float, default=600.0)
    parser.add_argument('--robots', type=int, default=20)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix='tycho-export-bench-') as directory:
        path = os.path.join(directory, 'tycho-experiment-20261220-120000-summary.bag')
        write_bag(path, args.seconds, args.robots)
        for fmt in ('csv', 'parquet'):
            cost = run_timed(['rosrun', 'tycho_recorder', 'export', path, '--quiet', '--format', fmt, '--camera-poses'])
            outputs = sum(os.path.getsize(os.path.join(directory, n)) for n in os.listdir(directory)
                          if n.endswith('.' + fmt))
            print('%g s bag (%.0f MB, %d robots), --format %s with --camera-poses: %.1f s wall, %.1f s CPU; tables '
                  '%.0f MB; peak RSS %.0f MB' % (args.seconds, os.path.getsize(path) / 1e6, args.robots, fmt, cost.wall,
                                                 cost.cpu, outputs / 1e6, cost.peak_mb))


if __name__ == '__main__':
    main()
