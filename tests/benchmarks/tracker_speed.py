#!/usr/bin/env python3
"""Benchmark of the tracker: milliseconds per frame and frames per CPU-second on simulated
1620 × 1220 frames at 15 fps, each camera's read by its own tracker as image_proc leaves them (raw
Bayer frames with lens distortion, debayered and rectified to grey; default realism; detection, corner
refinement, both messages) with 20 and 50 tags, for the original's detector settings and the pipeline's
(tycho_launchers/config/tracker_detector.yaml); then the latency from image stamp to the
publication of positions_stamped, p50 / p95, with three trackers fed 3 × 15 fps by the simulated arena
(multi_camera.launch camera:=sim, on a private roscore).

    tools/ws-env python3 tests/benchmarks/tracker_speed.py [--frames N] [--seconds S] [--no-latency]
"""
import argparse
import os
import tempfile
import threading
import time

import numpy as np
import rospkg
import yaml

from tycho_common.processes import Launches, start_roscore, stop_group
from tycho_sim.arena import Arena
from tycho_tracker.tracker import MarkerTracker


def detection_speed(frames_per_camera):
    config = os.path.join(rospkg.RosPack().get_path('tycho_launchers'), 'config', 'tracker_detector.yaml')
    with open(config) as stream:
        settings = {'original': {}, 'pipeline': yaml.safe_load(stream)}
    for tags in (20, 50):
        arena = Arena(robot_ids=range(tags), seed=1, realism='default')
        frames = [[] for _ in arena.cameras]          # per camera: what its tracker reads, at 15 fps
        for _ in range(frames_per_camera):
            arena.step(1.0 / 15)
            for camera_frames, image in zip(frames, arena.tracked_images(arena.render())):
                camera_frames.append(image)
        for name, overrides in settings.items():
            trackers = [MarkerTracker.from_config(overrides) for _ in arena.cameras]
            wall, cpu = time.perf_counter(), time.process_time()
            for k in range(frames_per_camera):
                for tracker, camera_frames in zip(trackers, frames):
                    tracker.messages(camera_frames[k], k // 15, int(k % 15 / 15.0 * 1e9))
            wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
            count = frames_per_camera * len(trackers)
            print('detect %2d tags, %-8s settings: %5.1f ms per frame, %5.1f frames per CPU-second'
                  % (tags, name, wall / count * 1e3, count / cpu))


def latency(seconds, robot_counts):
    """One private roscore (rospy joins a single master per process), one run per robot count."""
    with tempfile.TemporaryDirectory(prefix='tycho-bench-') as home:
        core, env = start_roscore(home)
        try:
            import rospy
            from std_msgs.msg import UInt32MultiArray
            rospy.init_node('tracker_latency_benchmark', anonymous=True, disable_signals=True)
            samples, lock = [], threading.Lock()

            def on_positions(msg):
                now = rospy.get_time()
                with lock:
                    samples.append(now - (msg.data[0] + msg.data[1] * 1e-9))
            for cam in ('camera_0', 'camera_1', 'camera_2'):
                rospy.Subscriber('/%s/tracker/positions_stamped' % cam, UInt32MultiArray, on_positions)
            calibration = os.path.join(home, 'calibration')
            os.makedirs(calibration)
            for i in range(3):
                with open(os.path.join(calibration, 'camera_%d_transformer.yaml' % i), 'w') as stream:
                    stream.write('x_offset: -800.0\ny_offset: 600.0\nangular_offset: 0.0\nscale_factor: 0.002\n')
            for robots in robot_counts:
                launches = Launches(env, home)
                try:
                    launches.start('tycho_launchers', 'multi_camera.launch', camera='sim', robot_count=robots,
                                   calibration_dir=calibration)
                    time.sleep(8.0)
                    with lock:
                        del samples[:]
                    time.sleep(seconds)
                    with lock:
                        values = np.array(samples)
                finally:
                    launches.stop_all()
                if len(values) == 0:
                    print('latency %2d tags: no positions_stamped received' % robots)
                    continue
                print('latency %2d tags, 3 cameras at 15 fps: p50 %.0f ms, p95 %.0f ms, %.1f frames/s '
                      'processed (of 45 offered)' % (robots, np.percentile(values, 50) * 1e3,
                                                     np.percentile(values, 95) * 1e3, len(values) / seconds))
        finally:
            stop_group(core)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--frames', type=int, default=20, help='frames per camera per tag count (default 20)')
    parser.add_argument('--seconds', type=float, default=20.0, help='latency measurement length (default 20)')
    parser.add_argument('--no-latency', action='store_true', help='skip the ROS latency measurement')
    args = parser.parse_args()
    detection_speed(args.frames)
    if not args.no_latency:
        latency(args.seconds, (20, 50))


if __name__ == '__main__':
    main()
