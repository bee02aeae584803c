#!/usr/bin/env python3
"""Benchmark of the built-in fusion's cost: CPU % of the fusion node (one core = 100 %) with N tags
seen by three cameras at 15 fps and 30 Hz output, fed synthetic camera odometry by a separate process
which also subscribes to every output, as ARGoS does.

    tools/ws-env python3 tests/benchmarks/fusion_cost.py [--tags 20 50] [--seconds S]
"""
import argparse
import math
import os
import subprocess
import sys
import tempfile
import time

from tycho_common.processes import start_roscore, stop_group

WORKSPACE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
UKF_CONFIG = os.path.join(WORKSPACE, 'src', 'tycho_launchers', 'config', 'ukf_tycho.yaml')


def feed(tags):
    """Publishes /camera_<i>/epuck_<j>/odom for `tags` tags on circles, 15 fps per camera, and
    subscribes to every /epuck_<j>/odometry/filtered."""
    import rospy
    from tycho_common.odometry import planar_odometry
    from nav_msgs.msg import Odometry
    rospy.init_node('fusion_feeder', anonymous=True)
    covariance = [1e-6 if i in (0, 7, 35) else 0.0 for i in range(36)]
    # Like ARGoS, consume every output.
    outputs = [rospy.Subscriber('/epuck_%d/odometry/filtered' % j, Odometry, lambda m: None) for j in range(tags)]
    pubs = [[rospy.Publisher('/camera_%d/epuck_%d/odom' % (c, j), Odometry, queue_size=20) for j in range(tags)]
            for c in range(3)]
    time.sleep(2.0)
    rate = rospy.Rate(15)
    while not rospy.is_shutdown():
        stamp = rospy.Time.now()
        t = stamp.to_sec()
        for c in range(3):
            for j in range(tags):
                a = 0.1 * t + j
                msg = planar_odometry(stamp, 'odom', 'base_link_%d' % j, math.cos(a), math.sin(a), a + math.pi / 2,
                                      covariance)
                pubs[c][j].publish(msg)
        rate.sleep()


def cpu_seconds(pid):
    with open('/proc/%d/stat' % pid) as stream:
        fields = stream.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / float(os.sysconf('SC_CLK_TCK'))


def measure(tags, seconds, env, home):
    fusion = subprocess.Popen(['rosrun', 'tycho_fusion', 'fusion', '_tags:=%s' % list(range(tags))], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    feeder = subprocess.Popen([sys.executable, __file__, '--feed', str(tags)], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        time.sleep(8.0)
        node_pid = int(subprocess.check_output(['pgrep', '-P', str(fusion.pid)]).split()[0]) \
            if subprocess.call(['pgrep', '-P', str(fusion.pid)], stdout=subprocess.DEVNULL) == 0 else fusion.pid
        start_cpu, start = cpu_seconds(node_pid), time.time()
        time.sleep(seconds)
        used = (cpu_seconds(node_pid) - start_cpu) / (time.time() - start)
        print('built-in fusion, %d tags x 3 cameras at 15 fps, 30 Hz output: %.1f %% of one core'
              % (tags, used * 100))
    finally:
        stop_group(feeder)
        stop_group(fusion)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--tags', type=int, nargs='+', default=[20, 50])
    parser.add_argument('--seconds', type=float, default=20.0)
    parser.add_argument('--feed', type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.feed:
        feed(args.feed)
        return
    with tempfile.TemporaryDirectory(prefix='tycho-bench-') as home:
        core, env = start_roscore(home)
        try:
            subprocess.check_call(['rosparam', 'load', UKF_CONFIG, '/fusion'], env=env)
            for tags in args.tags:
                measure(tags, args.seconds, env, home)
        finally:
            stop_group(core)


if __name__ == '__main__':
    main()
