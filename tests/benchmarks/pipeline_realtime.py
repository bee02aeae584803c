#!/usr/bin/env python3
"""Benchmark of the whole pipeline in real time: the simulated arena (the cameras of --arena, by default
the shipped three, at 15 fps, real_time_factor 1, wall-clock time; by default raw Bayer images through
image_proc, as the real cameras), a tracker and a transformer per camera and the built-in fusion
(multi_camera.launch camera:=sim fusion:=builtin). With --factor below 1 the arena runs on simulated
time at that fraction of real time (every frame processed where real time would drop some; latencies
then not printed). Prints, over --seconds of wall time after a warm-up:
frames processed of frames sent per camera (stamps of tracker/marker_corners among those of
camera/camera_info, which the arena publishes with every image), latency image stamp → fused pose
received (the fusion stamps each output with the newest measurement it used) p50/p95, fused accuracy
against ground truth (RMSE position, yaw), and CPU (% of one core) and RSS (MB, at the start and the
end of the measurement) of every node; last, each camera's pipeline (image_proc, tracker,
transformer): its CPU per frame processed, the figure that says how many cameras a host holds.

    tools/ws-env python3 tests/benchmarks/pipeline_realtime.py [--robots 20] [--seconds 60]
                                                              [--search regions|full]
                                                              [--camera-output raw|rectified]
                                                              [--tracker-image image_rect|image_rect_color]
                                                              [--arena ARENA_YAML] [--factor 1]
                                                              [--calibration board|truth]
"""
import argparse
import math
import os
import sys
import time

WORKSPACE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(WORKSPACE, 'tests'))

from ros_helpers import calibrated_sim_session, cpu_seconds, memory_mb, node_pid  # noqa: E402

#: Where each frame is on its way, as received here: (stage, topic in the camera's namespace, type).
STAGES = (('simulator sent', 'camera/camera_info', 'sensor_msgs/CameraInfo'),
          ('tracker done', 'tracker/marker_corners', 'tycho_msgs/MarkerCorners'),
          ('transformer done', 'tag_poses', 'tycho_msgs/TagPoses'))


def percentile(values, q):
    import numpy as np
    return float(np.percentile(values, q)) if values else float('nan')


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--robots', type=int, default=20)
    parser.add_argument('--seconds', type=float, default=60.0, help='wall seconds measured (600 for the memory run)')
    parser.add_argument('--search', default='regions', help='the trackers\' search (regions or full)')
    parser.add_argument('--camera-output', default='raw', help='the simulated cameras\' output (raw or rectified)')
    parser.add_argument('--tracker-image', default='image_rect',
                        help='what the trackers read (image_rect: grey, or image_rect_color)')
    parser.add_argument('--arena', default='', help='the arena description (default: the shipped one)')
    parser.add_argument('--calibration', choices=('board', 'truth'), default='board',
                        help='the cameras\' calibration: the board\'s, or the simulator\'s true poses (quicker)')
    parser.add_argument('--factor', type=float, default=1.0,
                        help='real_time_factor; below 1 on simulated time (default 1: real time, wall clock)')
    args = parser.parse_args()
    from tycho_common.arena import camera_names, load_arena
    arena = os.path.abspath(args.arena) if args.arena else ''
    cameras = camera_names(load_arena(arena or None))
    real_time = args.factor >= 1.0
    launch_args = {'arena': arena} if arena else {}
    if not real_time:
        launch_args.update(use_sim_time='true', real_time_factor=args.factor)
    with calibrated_sim_session('pipeline_benchmark', args.calibration, arena) as (rospy, launches, home, calibration):
        import rosnode
        from roslib.message import get_message_class
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import CameraInfo
        from tycho_msgs.msg import MarkerCorners
        from tycho_common.probe import TopicRecorder
        from tycho_sim.evaluation import TruthTrack, fused_errors, rmse

        launches.start('tycho_launchers', 'multi_camera.launch', camera='sim', fusion='builtin',
                       robot_count=args.robots, calibration_dir=calibration, search=args.search,
                       camera_output=args.camera_output, tracker_image=args.tracker_image, **launch_args)
        arrivals = []

        def fused(msg):
            arrivals.append(time.time() - msg.header.stamp.to_sec())

        topics = {'/%s/camera/camera_info' % c: CameraInfo for c in cameras}
        topics.update({'/%s/tracker/marker_corners' % c: MarkerCorners for c in cameras})
        topics.update({'/sim/epuck_%d/ground_truth' % j: Odometry for j in range(args.robots)})
        topics.update({'/epuck_%d/odometry/filtered' % j: Odometry for j in range(args.robots)})
        recorder = TopicRecorder(rospy, topics)
        latency = [rospy.Subscriber('/epuck_%d/odometry/filtered' % j, Odometry, fused, queue_size=100)
                   for j in range(args.robots)]
        stages = {}     # (stage, camera) → [image stamp → received s]

        def reached(msg, key):
            stages.setdefault(key, []).append(time.time() - msg.header.stamp.to_sec())

        for camera in cameras:
            for stage, topic, kind in STAGES:
                latency.append(rospy.Subscriber('/%s/%s' % (camera, topic), get_message_class(kind), reached,
                                                callback_args=(stage, camera), queue_size=100))
        recorder.wait_until(lambda m: all(m['/epuck_%d/odometry/filtered' % j] for j in range(args.robots)), 120,
                            'fused output for every robot')
        time.sleep(10.0)                                   # warm-up
        nodes = [n for n in rosnode.get_node_names() if not n.startswith(('/pipeline_benchmark', '/rosout'))]
        pids = {n: node_pid(rospy, n) for n in nodes}
        recorder.clear()
        del arrivals[:]
        stages.clear()
        cpu = {n: cpu_seconds(p) for n, p in pids.items()}
        rss_start = {n: memory_mb(p) for n, p in pids.items()}
        start = time.time()
        time.sleep(args.seconds)
        wall = time.time() - start
        cpu = {n: (cpu_seconds(p) - cpu[n]) / wall for n, p in pids.items()}
        rss_end = {n: memory_mb(p) for n, p in pids.items()}
        recorded = recorder.stop()
        waits = list(arrivals)
        stage_waits = {key: list(values) for key, values in stages.items()}
        for subscriber in latency:
            subscriber.unregister()

    print('%d robots, %d cameras, search %s, camera output %s, trackers read %s, %.0f s %s'
          % (args.robots, len(cameras), args.search, args.camera_output, args.tracker_image, wall,
             'at real time (wall clock)' if real_time else 'of wall time at x%g simulated time' % args.factor))
    processed = {}
    for camera in cameras:
        sent = {m.header.stamp for m in recorded['/%s/camera/camera_info' % camera]}
        done = {m.header.stamp for m in recorded['/%s/tracker/marker_corners' % camera]}
        processed[camera] = len(done & sent)
        print('%s: %d of %d frames processed (%.1f %%)' % (camera, len(done & sent), len(sent),
                                                            100.0 * len(done & sent) / max(len(sent), 1)))
    for stage, _, _ in (STAGES if real_time else ()):
        print('image stamp → %s: %s' % (stage, ', '.join(
            '%s p50 %.0f / p95 %.0f ms' % (camera, 1e3 * percentile(stage_waits.get((stage, camera), []), 50),
                                           1e3 * percentile(stage_waits.get((stage, camera), []), 95))
            for camera in cameras)))
    if real_time:
        print('image stamp → fused pose received: p50 %.0f ms, p95 %.0f ms (%d outputs)'
              % (1e3 * percentile(waits, 50), 1e3 * percentile(waits, 95), len(waits)))
    positions, yaws = [], []
    for j in range(args.robots):
        track = TruthTrack(recorded['/sim/epuck_%d/ground_truth' % j])
        errors = fused_errors(recorded['/epuck_%d/odometry/filtered' % j], track)
        positions += [e[1] for e in errors]
        yaws += [e[2] for e in errors]
    print('fused accuracy: position RMSE %.2f mm, yaw RMSE %.2f deg' % (rmse(positions) * 1e3,
                                                                        math.degrees(rmse(yaws))))
    total = 0.0
    for name in sorted(pids):
        total += cpu[name]
        print('  %-28s CPU %5.1f %%  RSS %6.1f → %6.1f MB' % (name, 100 * cpu[name], rss_start[name], rss_end[name]))
    print('  all nodes: %.1f %% of one core (the machine has %d)' % (100 * total, os.cpu_count()))
    for camera in cameras:
        mine = [name for name in pids if name.startswith('/%s/' % camera)]
        per_frame = sum(cpu[name] for name in mine) * wall / max(processed[camera], 1)
        print('  %s pipeline (%s): %.1f ms of CPU per frame processed' % (
            camera, ', '.join(name[len(camera) + 2:] for name in sorted(mine)), 1e3 * per_frame))


if __name__ == '__main__':
    main()
