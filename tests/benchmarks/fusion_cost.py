#!/usr/bin/env python3
"""Benchmark of the built-in fusion: CPU % of the fusion node (one core = 100 %) with N tags seen by
three cameras at 15 fps sharing their stamps (so one output per tag and frame), fed synthetic camera
frames (tycho_msgs/TagPoses) by a separate process which also subscribes to every output, as ARGoS
does; then the end-to-end latency, image stamp → fused pose received, p50 / p95, of the whole simulated
system (multi_camera.launch camera:=sim fusion:=builtin)
with N robots, in real time and at half speed on simulated time.

    tools/ws-env python3 tests/benchmarks/fusion_cost.py [--tags 20 50] [--seconds S] [--no-latency]
"""
import argparse
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from tycho_common.processes import Launches, start_roscore, stop_group

WORKSPACE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
UKF_CONFIG = os.path.join(WORKSPACE, 'src', 'tycho_launchers', 'config', 'ukf_tycho_absolute.yaml')   # multi_camera.launch's


def feed(tags):
    """Publishes /camera_<i>/tag_poses with `tags` tags on circles, 15 fps per camera, and views that
    cover them; subscribes to every /epuck_<j>/odometry/filtered."""
    import rospy
    from geometry_msgs.msg import PolygonStamped
    from nav_msgs.msg import Odometry
    from tycho_common.odometry import tag_poses_message, view_message
    from tycho_msgs.msg import TagPoses
    rospy.init_node('fusion_feeder', anonymous=True)
    covariance = [1e-6, 0, 0, 0, 1e-6, 0, 0, 0, 1e-6]
    for j in range(tags):   # like ARGoS, consume every output
        rospy.Subscriber('/epuck_%d/odometry/filtered' % j, Odometry, lambda m: None)
    pubs = [rospy.Publisher('/camera_%d/tag_poses' % c, TagPoses, queue_size=20) for c in range(3)]
    views = [rospy.Publisher('/camera_%d/view' % c, PolygonStamped, queue_size=1, latch=True) for c in range(3)]
    for view in views:
        view.publish(view_message(rospy.Time(), 'odom', ((-2, -2), (2, -2), (2, 2), (-2, 2))))
    time.sleep(2.0)
    rate = rospy.Rate(15)
    while not rospy.is_shutdown():
        stamp = rospy.Time.now()
        t = stamp.to_sec()
        poses = [(j, math.cos(0.1 * t + j), math.sin(0.1 * t + j), 0.1 * t + j + math.pi / 2) for j in range(tags)]
        for c in range(3):
            pubs[c].publish(tag_poses_message(stamp, 'odom', poses, covariance))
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
        print('built-in fusion, %d tags x 3 cameras at 15 fps: %.1f %% of one core'
              % (tags, used * 100))
    finally:
        stop_group(feeder)
        stop_group(fusion)


def end_to_end_latency(robots, seconds, env, home, speed):
    """(p50, p95) in ms of image stamp → fused output received, over outputs stamped with an image time."""
    import rospy
    from nav_msgs.msg import Odometry
    from rosgraph_msgs.msg import Clock
    received, clock = {}, {'now': 0.0}

    def now():
        # This node runs on wall time; with simulated time, latency is measured on /clock.
        return clock['now'] if speed != 1.0 else rospy.get_time()
    calibration = os.path.join(home, 'calibration')
    launches = Launches(env, home)
    try:
        if not os.path.isdir(calibration):
            launches.start('tycho_launchers', 'transformer_calibration.launch', camera='sim',
                           calibration_dir=calibration).wait(600)
            launches.stop_all()
        image_stamps = set()
        subscribers = [rospy.Subscriber('/camera_2/epuck_%d/odom' % j, Odometry,
                                        lambda m: image_stamps.add(m.header.stamp)) for j in range(robots)]
        subscribers += [rospy.Subscriber('/epuck_%d/odometry/filtered' % j, Odometry,
                                         lambda m: received.setdefault(m.header.stamp, now()))
                        for j in range(robots)]
        subscribers.append(rospy.Subscriber('/clock', Clock, lambda m: clock.update(now=m.clock.to_sec())))
        args = {'use_sim_time': 'true', 'real_time_factor': speed} if speed != 1.0 else {}
        launches.start('tycho_launchers', 'multi_camera.launch', camera='sim', fusion='builtin', robot_count=robots,
                       last_tag=robots - 1, calibration_dir=calibration, **args)
        time.sleep(15.0)
        received.clear()
        time.sleep(seconds / speed)
        for subscriber in subscribers:
            subscriber.unregister()
    finally:
        launches.stop_all()
    # Fused stamps pass through float seconds (as in robot_localization): equal to an image's to
    # within a microsecond, not always to the nanosecond.
    images = np.array(sorted(s.to_sec() for s in image_stamps))
    stamps = np.array([s.to_sec() for s in received])
    arrived = np.array(list(received.values()))
    nearest = images[np.clip(np.searchsorted(images, stamps), 1, len(images) - 1) - np.array([1, 0])[:, None]]
    on_image = np.min(np.abs(nearest - stamps), axis=0) < 2e-6
    latencies = (arrived[on_image] - stamps[on_image]) * 1e3
    return np.percentile(latencies, 50), np.percentile(latencies, 95)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--tags', type=int, nargs='+', default=[20, 50])
    parser.add_argument('--seconds', type=float, default=40.0, help='per measurement (shorter runs vary more)')
    parser.add_argument('--feed', type=int, help=argparse.SUPPRESS)
    parser.add_argument('--no-latency', action='store_true', help='skip the end-to-end latency runs')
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
            if not args.no_latency:
                import rospy
                rospy.init_node('fusion_benchmark', anonymous=True, disable_signals=True)
                for speed in (1.0, 0.5):
                    for robots in args.tags:
                        p50, p95 = end_to_end_latency(robots, args.seconds, env, home, speed)
                        print('end-to-end latency, %d robots, %s: image stamp -> fused pose p50 %.0f ms, p95 %.0f ms'
                              % (robots, 'real time' if speed == 1.0 else 'half speed (simulated ms)', p50, p95))
        finally:
            stop_group(core)


if __name__ == '__main__':
    main()
