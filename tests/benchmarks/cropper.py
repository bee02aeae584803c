#!/usr/bin/env python3
"""Benchmark of cropping: CPU per processed frame of each camera's tracker (and cropper node, when
there is one) with crop:=false and with crop:=true, on the simulated arena (20 robots, 1620 × 1220
frames) with the whole pipeline; the region of interest is the image less a 20 px border, so that
both runs detect the same tags. Also what an image_cropped consumer costs the cropper node.

    tools/ws-env python3 tests/benchmarks/cropper.py [--seconds S] [--speed F]
"""
import argparse
import os
import sys
import time

WORKSPACE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(WORKSPACE, 'tests'))

from ros_helpers import calibrated_sim_session, cpu_seconds, node_pid  # noqa: E402
from tycho_common.crop import polygon_yaml  # noqa: E402

BORDER = [(20, 20), (1599, 20), (1599, 1199), (20, 1199)]
CAMERAS = ('camera_0', 'camera_1', 'camera_2')


def measure(rospy, seconds, nodes):
    """(CPU seconds of each camera's `nodes`, frames each camera's tracker published) over `seconds`."""
    from std_msgs.msg import UInt32MultiArray
    frames = {c: [] for c in CAMERAS}
    subscribers = [rospy.Subscriber('/%s/tracker/positions_stamped' % c, UInt32MultiArray,
                                    lambda m, c=c: frames[c].append(1), queue_size=100) for c in CAMERAS]
    pids = {c: [node_pid(rospy, '/%s/%s' % (c, n)) for n in nodes] for c in CAMERAS}
    time.sleep(2.0)
    before = {c: sum(cpu_seconds(p) for p in pids[c]) for c in CAMERAS}
    counted = {c: len(frames[c]) for c in CAMERAS}
    time.sleep(seconds)
    used = {c: sum(cpu_seconds(p) for p in pids[c]) - before[c] for c in CAMERAS}
    done = {c: len(frames[c]) - counted[c] for c in CAMERAS}
    for subscriber in subscribers:
        subscriber.unregister()
    return used, done


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--seconds', type=float, default=40.0, help='wall seconds of each measurement')
    parser.add_argument('--speed', type=float, default=0.5, help='real_time_factor of the arena (simulated time)')
    args = parser.parse_args()
    with calibrated_sim_session('cropper_benchmark') as (rospy, launches, home, calibration):
        from sensor_msgs.msg import Image
        for camera in CAMERAS:
            with open(os.path.join(home, '%s_cropper.yaml' % camera), 'w') as stream:
                stream.write(polygon_yaml(BORDER))
        results = {}
        for crop in ('false', 'true'):
            launches.start('tycho_launchers', 'multi_camera.launch', camera='sim', fusion='builtin', crop=crop,
                           crop_dir=home, calibration_dir=calibration, real_time_factor=args.speed,
                           use_sim_time='true')
            time.sleep(25.0)
            nodes = ['tracker'] + (['cropper'] if crop == 'true' else [])
            results[crop] = measure(rospy, args.seconds, nodes)
            if crop == 'true':
                consumer = rospy.Subscriber('/camera_0/image_cropped', Image, lambda m: None, queue_size=1,
                                            buff_size=64 << 20)
                time.sleep(3.0)
                served = measure(rospy, args.seconds / 2, ['cropper'])
                consumer.unregister()
            launches.stop_all()
        print('arena at %.2f × real time, 20 robots; CPU per processed frame (tracker + cropper node)' % args.speed)
        for camera in CAMERAS:
            costs = {}
            for crop, (used, done) in results.items():
                costs[crop] = 1e3 * used[camera] / max(done[camera], 1)
            print('%s: crop:=false %.1f ms (%d frames), crop:=true %.1f ms (%d frames): %+.1f %%' % (
                camera, costs['false'], results['false'][1][camera], costs['true'], results['true'][1][camera],
                100.0 * (costs['true'] / costs['false'] - 1)))
        used, _ = served
        print('cropper node of camera_0 serving image_cropped to one consumer: %.0f %% of one core'
              % (100.0 * used['camera_0'] / (args.seconds / 2)))


if __name__ == '__main__':
    main()
