#!/usr/bin/env python3
"""Benchmark of the RViz markers node (tycho_monitor markers): its CPU (one core = 100 %) while nobody
subscribes to /tycho/markers and while someone does, with the simulated arena running the whole
pipeline with the built-in fusion; and the size of a MarkerArray.

    tools/ws-env python3 tests/benchmarks/monitor.py [--robots N] [--seconds S] [--speed F]
"""
import argparse
import os
import subprocess
import sys
import time

WORKSPACE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(WORKSPACE, 'tests'))

from ros_helpers import calibrated_sim_session, cpu_seconds  # noqa: E402


def markers_pid():
    found = subprocess.run(['pgrep', '-f', 'tycho_monitor/markers'], stdout=subprocess.PIPE).stdout.split()
    if len(found) != 1:
        raise SystemExit('expected one markers process, found %d' % len(found))
    return int(found[0])


def share(pid, seconds):
    """CPU share of `pid` over the next `seconds` wall seconds."""
    before, start = cpu_seconds(pid), time.time()
    time.sleep(seconds)
    return (cpu_seconds(pid) - before) / (time.time() - start)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--robots', type=int, default=20, help='simulated robots')
    parser.add_argument('--seconds', type=float, default=30.0, help='wall seconds of each measurement')
    parser.add_argument('--speed', type=float, default=1.0, help='real_time_factor of the arena (simulated time if not 1)')
    args = parser.parse_args()
    with calibrated_sim_session('monitor_benchmark') as (rospy, launches, home, calibration):
        from visualization_msgs.msg import MarkerArray
        launches.start('tycho_launchers', 'multi_camera.launch', camera='sim', fusion='builtin',
                       robot_count=args.robots, calibration_dir=calibration, real_time_factor=args.speed,
                       **({'use_sim_time': 'true'} if args.speed != 1.0 else {}))
        time.sleep(20.0)
        pid = markers_pid()
        idle = share(pid, args.seconds)
        sizes = []
        subscriber = rospy.Subscriber('/tycho/markers', MarkerArray, lambda m: sizes.append(len(m.markers)))
        time.sleep(5.0)
        drawing = share(pid, args.seconds)
        subscriber.unregister()
        print('%d robots, arena at %.2f × real time' % (args.robots, args.speed))
        print('markers node, nobody subscribed: %.2f %% of one core' % (100.0 * idle))
        print('markers node, RViz (one subscriber): %.2f %% of one core; %d arrays received, %d markers each'
              % (100.0 * drawing, len(sizes), sizes[-1] if sizes else 0))


if __name__ == '__main__':
    main()
