#!/usr/bin/env python3
"""Accuracy of re-fusion with a corrected calibration, on the simulated arena: two experiments
recorded (multi_camera.launch camera:=sim fusion:=builtin record:=true, --robots robots, --seconds
simulated s at half real time) with the same seed, one with the cameras calibrated as the
calibration found them, one with camera 1's position --shift off in x; the second re-fused with the
right calibration (reprocess.launch calibration_dir:=…) and with its own (which must give its recorded
poses back). Printed for each: every camera's p95 position error and the fused RMSE against the
simulator's truth.

    tools/ws-env python3 tests/benchmarks/reprocess_accuracy.py [--seconds 60] [--robots 20] [--shift 0.005]
"""
import argparse
import math
import os
import shutil
import sys
import time

import yaml

WORKSPACE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(WORKSPACE, 'tests'))
from ros_helpers import calibrated_sim_session  # noqa: E402

CAMERAS = ['camera_0', 'camera_1', 'camera_2']


def record(rospy, launches, calibration, directory, robots, seconds):
    """(summary bag, {tag: [ground truth]}) of one recorded experiment."""
    from nav_msgs.msg import Odometry
    from std_srvs.srv import Trigger
    from tycho_common.probe import SimClock, TopicRecorder
    from tycho_common.processes import stop_group
    truth = TopicRecorder(rospy, {'/sim/epuck_%d/ground_truth' % j: Odometry for j in range(robots)})
    process = launches.start('tycho_launchers', 'multi_camera.launch', camera='sim', fusion='builtin',
                             robot_count=robots, last_tag=robots - 1, calibration_dir=calibration, use_sim_time='true',
                             real_time_factor=0.5, record='true', record_video='false', record_dir=directory,
                             min_free_gb=0)
    clock = SimClock(rospy)
    try:
        clock.wait_until(3.0, timeout=300)
        rospy.wait_for_service('/recorder/start', 120)
        time.sleep(5.0)          # every pipeline running
        rospy.ServiceProxy('/recorder/start', Trigger)()
        begin = clock.now()
        clock.wait_until(begin + seconds, timeout=10 * seconds + 300)
        rospy.ServiceProxy('/recorder/stop', Trigger)()
        deadline = time.time() + 60
        while time.time() < deadline and not any(n.endswith('-summary.bag') for n in os.listdir(directory)):
            time.sleep(0.5)
    finally:
        clock.stop()
        recorded = truth.stop()
        stop_group(process)
    bag = next(os.path.join(directory, n) for n in os.listdir(directory) if n.endswith('-summary.bag'))
    return bag, {j: recorded['/sim/epuck_%d/ground_truth' % j] for j in range(robots)}


def reprocessed(launches, bag, robots, **args):
    process = launches.start('tycho_launchers', 'reprocess.launch', bag=bag, last_tag=robots - 1, **args)
    process.wait(1800)
    log = open(process.log_path).read()
    if 'reprocess: wrote' not in log:
        raise RuntimeError('reprocess.launch failed: %s' % log[-2000:])
    return log.split('reprocess: wrote ', 1)[1].split(':', 1)[0]


def line(what, path, truth):
    from tycho_sim.evaluation import bag_accuracy
    per_camera, fused = bag_accuracy(path, truth, CAMERAS)
    print('  %-46s p95 %s; fused RMSE %.3f mm' % (what, ', '.join('%s %.3f mm' % (name, per_camera[name] * 1e3)
                                                                   for name in CAMERAS), fused * 1e3))


def largest_difference(first, second):
    """(the largest distance between two bags' fused poses of one tag and stamp, how many there are)."""
    from tycho_sim.evaluation import bag_odometry

    def keyed(path):
        return {(tag, m.header.stamp.to_nsec()): (m.pose.pose.position.x, m.pose.pose.position.y)
                for tag, msgs in bag_odometry(path)[1].items() for m in msgs}
    a, b = keyed(first), keyed(second)
    common = set(a) & set(b)
    return max((math.hypot(a[k][0] - b[k][0], a[k][1] - b[k][1]) for k in common), default=float('nan')), len(common)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--seconds', type=float, default=60.0)
    parser.add_argument('--robots', type=int, default=20)
    parser.add_argument('--shift', type=float, default=0.005)
    args = parser.parse_args()
    with calibrated_sim_session('reprocess_accuracy') as (rospy, launches, home, calibration):
        wrong = os.path.join(home, 'wrong')
        shutil.copytree(calibration, wrong)
        path = os.path.join(wrong, 'camera_1_transformer.yaml')
        with open(path) as stream:
            values = yaml.safe_load(stream)
        values['camera_pose']['position'][0] += args.shift
        with open(path, 'w') as stream:
            yaml.safe_dump(values, stream)
        runs = {}
        for name, directory in (('right', calibration), ('wrong', wrong)):
            os.makedirs(os.path.join(home, name + '-bags'))
            runs[name] = record(rospy, launches, directory, os.path.join(home, name + '-bags'), args.robots,
                                args.seconds)
            launches.stop_all()
        bag, truth = runs['wrong']
        again = reprocessed(launches, bag, args.robots)
        corrected = reprocessed(launches, bag, args.robots, calibration_dir=calibration)
        print('%d robots, %g s recorded at half real time, camera 1 calibrated %g mm off in x:'
              % (args.robots, args.seconds, args.shift * 1e3))
        line('recorded, right calibration', runs['right'][0], runs['right'][1])
        line('recorded, camera 1 wrong', bag, truth)
        line('re-fused with the right calibration', corrected, truth)
        largest, compared = largest_difference(bag, again)
        print('  re-fused with the calibration in force: %d fused poses at the recorded stamps, the largest '
              'difference %.2g mm' % (compared, largest * 1e3))


if __name__ == '__main__':
    main()
