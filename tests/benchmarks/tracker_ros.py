#!/usr/bin/env python3
"""Benchmark of the tracker with ROS in the loop: --frames simulated 1620 × 1220 frames of camera 2
(default realism, the robots moving) as image_proc's camera/image_rect holds them (mono8: the raw Bayer
frame with lens distortion, debayered and rectified), published as sensor_msgs/Image at --rate Hz to one
tracker node (as camera_pipeline.launch runs it); CPU of the tracker process per processed frame (from
/proc: message deserialisation, detection, both messages), frames processed of frames sent, and the
tags found per frame, for 20 and 50 tags, with the full-frame and the region search.

    tools/ws-env python3 tests/benchmarks/tracker_ros.py [--frames 150] [--rate 5] [--tags 20 50]
                                                        [--search full regions]
"""
import argparse
import os
import sys
import tempfile
import time

WORKSPACE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(WORKSPACE, 'tests'))

from ros_helpers import EXAMPLE_CALIBRATION, cpu_seconds, node_pid  # noqa: E402
from tycho_common.processes import Launches, start_roscore, stop_group  # noqa: E402

ONE_CAMERA = os.path.join(WORKSPACE, 'tests', 'integration', 'launch', 'one_camera.launch')


def frames_of(tags, count):
    from tycho_sim.arena import Arena
    from tycho_sim.lens import Rectifier
    arena = Arena(robot_ids=range(tags), seed=1, realism='default')
    rectifier = Rectifier(arena.cameras[2].info)      # image_proc's image_rect of the raw frame
    frames = []
    for _ in range(count):
        arena.step(1 / 15.0)
        frames.append(rectifier.mono(arena.renderers[2].render(arena.scene, arena.frame)))
    return frames


def run(rospy, launches, home, tags, frames, rate, search):
    from sensor_msgs.msg import Image
    from std_msgs.msg import UInt32MultiArray
    received = []
    subscriber = rospy.Subscriber('/camera_0/tracker/positions_stamped', UInt32MultiArray,
                                  lambda m: received.append((len(m.data) - 2) // 9), queue_size=500)
    publisher = rospy.Publisher('/camera_0/camera/image_rect', Image, queue_size=2)
    launches.start(None, ONE_CAMERA, calibration_dir=home, search=search)
    deadline = time.time() + 60
    while publisher.get_num_connections() == 0 or subscriber.get_num_connections() == 0:
        assert time.time() < deadline, 'the tracker did not connect'
        time.sleep(0.1)
    pid = node_pid(rospy, '/camera_0/tracker')
    messages = []
    for frame in frames:
        msg = Image(height=frame.shape[0], width=frame.shape[1], encoding='mono8', step=frame.shape[1],
                    data=frame.tobytes())
        messages.append(msg)
    time.sleep(2.0)
    before, start = cpu_seconds(pid), time.time()
    for k, msg in enumerate(messages):
        msg.header.stamp = rospy.Time.now()
        publisher.publish(msg)
        time.sleep(max(0.0, start + (k + 1) / rate - time.time()))
    time.sleep(2.0)
    used = cpu_seconds(pid) - before
    subscriber.unregister()
    launches.stop_all()
    done = len(received)
    print('%d tags, search %s: %.1f ms of tracker CPU per processed frame, %d of %d frames processed, %.1f tags per frame'
          % (tags, search, 1e3 * used / max(done, 1), done, len(frames), sum(received) / max(done, 1)))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--frames', type=int, default=150)
    parser.add_argument('--rate', type=float, default=5.0, help='frames per second sent')
    parser.add_argument('--tags', type=int, nargs='+', default=[20, 50])
    parser.add_argument('--search', nargs='+', default=['full', 'regions'], help='the tracker\'s searches to measure')
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix='tycho-bench-') as home:
        with open(os.path.join(home, 'camera_0_transformer.yaml'), 'w') as stream:
            stream.write(EXAMPLE_CALIBRATION)
        core, env = start_roscore(home)
        import rospy
        rospy.init_node('tracker_ros_benchmark', anonymous=True, disable_signals=True)
        launches = Launches(env, home)
        try:
            for tags in args.tags:
                frames = frames_of(tags, args.frames)
                for search in args.search:
                    run(rospy, launches, home, tags, frames, args.rate, search)
        finally:
            launches.stop_all()
            stop_group(core)


if __name__ == '__main__':
    main()
