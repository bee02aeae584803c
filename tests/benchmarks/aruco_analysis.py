#!/usr/bin/env python3
"""Benchmark of the ArUco analysis: its wall and CPU time on --bags bags of --seconds each, written with
the rosbag API as the tracking system would record them (3 cameras at 15 fps, 50 tags, each seen by a
camera in about 70 % of its frames, with the views), analysed by `rosrun tycho_aruco aruco_analysis.py`.

    tools/ws-env python3 tests/benchmarks/aruco_analysis.py [--bags 10] [--seconds 60]
"""
import argparse
import os
import tempfile

import numpy as np

from child_cost import run_timed


def write_bags(directory, count, seconds):
    import rosbag
    import rospy
    from geometry_msgs.msg import Point32, PolygonStamped
    from nav_msgs.msg import Odometry
    from std_msgs.msg import UInt32MultiArray
    rng = np.random.default_rng(3)
    for k in range(count):
        with rosbag.Bag(os.path.join(directory, 'aruco-%02d.bag' % k), 'w') as bag:
            start = rospy.Time(1000 + 100 * k)
            for i in range(3):
                view = PolygonStamped()
                view.header.frame_id = 'odom'
                view.polygon.points = [Point32(x, y, 0) for x, y in ((-1.5, -1.5), (1.5, -1.5), (1.5, 1.5), (-1.5, 1.5))]
                bag.write('/camera_%d/view' % i, view, start)
            for n in range(int(seconds * 15)):
                stamp = start + rospy.Duration(n / 15.0)
                for i in range(3):
                    bag.write('/camera_%d/tracker/positions_stamped' % i,
                              UInt32MultiArray(data=[stamp.secs, stamp.nsecs]), stamp)
                    for j in np.nonzero(rng.random(50) < 0.7)[0]:
                        msg = Odometry()
                        msg.header.stamp = stamp
                        msg.pose.pose.position.x, msg.pose.pose.position.y = 0.01 * j, 0.1 * np.sin(n / 50.0)
                        bag.write('/camera_%d/epuck_%d/odom' % (i, j), msg, stamp)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--bags', type=int, default=10)
    parser.add_argument('--seconds', type=float, default=60.0)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix='tycho-aruco-bench-') as directory:
        write_bags(directory, args.bags, args.seconds)
        size = sum(os.path.getsize(os.path.join(directory, n)) for n in os.listdir(directory))
        cost = run_timed(['rosrun', 'tycho_aruco', 'aruco_analysis.py', directory])
        print('%d bags of %g s (%.0f MB): analysis %.1f s wall, %.1f s CPU (%.1f s per bag); peak RSS %.0f MB'
              % (args.bags, args.seconds, size / 1e6, cost.wall, cost.cpu, cost.wall / args.bags, cost.peak_mb))


if __name__ == '__main__':
    main()
