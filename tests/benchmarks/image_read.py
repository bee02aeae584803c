#!/usr/bin/env python3
"""Benchmark of receiving camera images through rospy: CPU of a subscriber process per 1620 × 1220 frame
(bgr8: 5.9 MB, mono8: 2.0 MB), which does nothing with the images but receive them (with the trackers'
malloc setting, tycho_common.memory), for each way of reading them:

    view   rospy.Subscriber with tycho_common.image_message.ImageView (the trackers' way)
    genpy  rospy.Subscriber with sensor_msgs/Image (genpy copies the pixels out)

    tools/ws-env python3 tests/benchmarks/image_read.py [--frames 300] [--rate 15] [--runs 3]
                                                       [--encoding bgr8|mono8]
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time

WORKSPACE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
HEIGHT, WIDTH = 1220, 1620
CHANNELS = {'bgr8': 3, 'mono8': 1}


def child(method, frames, channels):
    """The subscriber: prints its process CPU per frame between the first and the last frame."""
    import resource
    import threading

    import rospy
    from sensor_msgs.msg import Image

    from tycho_common.image_message import IMAGE_BUFF_SIZE, ImageView
    from tycho_common.memory import keep_freed_memory
    keep_freed_memory()   # as the trackers do
    rospy.init_node('image_read_%s' % method, disable_signals=True)
    cpu = []
    done = threading.Event()

    def on_image(msg):
        usage = resource.getrusage(resource.RUSAGE_SELF)
        cpu.append(usage.ru_utime + usage.ru_stime)
        assert len(msg.data) == HEIGHT * WIDTH * channels
        if len(cpu) == frames:
            done.set()
    data_class = ImageView if method == 'view' else Image
    rospy.Subscriber('/image', data_class, on_image, queue_size=1, buff_size=IMAGE_BUFF_SIZE)
    print('ready', flush=True)
    done.wait()
    print('%.3f %d' % (1e3 * (cpu[-1] - cpu[0]) / (len(cpu) - 1), len(cpu)), flush=True)


def measure(method, frames, rate, encoding, env):
    import rospy
    import numpy as np
    from sensor_msgs.msg import Image
    process = subprocess.Popen([sys.executable, os.path.abspath(__file__), '--child', method, '--frames', str(frames),
                                '--encoding', encoding],
                               stdout=subprocess.PIPE, env=env, universal_newlines=True)
    assert process.stdout.readline().strip() == 'ready'
    publisher = rospy.Publisher('/image', Image, queue_size=2)
    channels = CHANNELS[encoding]
    pixels = np.random.default_rng(0).integers(0, 256, HEIGHT * WIDTH * channels, dtype=np.uint8).tobytes()
    msg = Image(height=HEIGHT, width=WIDTH, encoding=encoding, step=WIDTH * channels, data=pixels)
    while publisher.get_num_connections() == 0:
        time.sleep(0.05)
    start, sent = time.time(), 0
    while process.poll() is None and sent < 3 * frames:
        msg.header.stamp = rospy.Time.now()
        publisher.publish(msg)
        sent += 1
        time.sleep(max(0.0, start + sent / rate - time.time()))   # paces the frames on wall time
    out, _ = process.communicate(timeout=30)
    publisher.unregister()
    per_frame, received = out.split()
    return float(per_frame), int(received), sent


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--frames', type=int, default=300)
    parser.add_argument('--rate', type=float, default=15.0)
    parser.add_argument('--runs', type=int, default=3)
    parser.add_argument('--methods', nargs='+', default=['view', 'genpy'])
    parser.add_argument('--encoding', choices=sorted(CHANNELS), default='bgr8')
    parser.add_argument('--child', help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        return child(args.child, args.frames, CHANNELS[args.encoding])
    sys.path.insert(0, os.path.join(WORKSPACE, 'tests'))
    from tycho_common.processes import start_roscore, stop_group
    with tempfile.TemporaryDirectory(prefix='tycho-bench-') as home:
        core, env = start_roscore(home)
        os.environ.update(env)
        import rospy
        rospy.init_node('image_read_benchmark', anonymous=True, disable_signals=True)
        try:
            results = {m: [] for m in args.methods}
            for _ in range(args.runs):
                for method in args.methods:   # interleaved: the machine's drift hits every method alike
                    results[method].append(measure(method, args.frames, args.rate, args.encoding, env))
            for method, runs in results.items():
                costs = sorted(r[0] for r in runs)
                print('%-6s %s ms of CPU per frame (median %.2f), frames received %s' % (
                    method, ', '.join('%.2f' % c for c in costs), costs[len(costs) // 2],
                    ', '.join('%d of %d' % r[1:] for r in runs)))
        finally:
            stop_group(core)


if __name__ == '__main__':
    main()
