#!/usr/bin/env python3
"""Benchmark of the recorder: CPU of the recorder node, of each rosbag recorder and of each compressor
(one core = 100 %), and the size of each bag per minute, while the simulated arena (20 robots, 15 fps
per camera) runs the whole pipeline with the built-in fusion and an experiment is recorded.

    tools/ws-env python3 tests/benchmarks/recorder.py [--seconds S] [--speed F]
"""
import argparse
import os
import subprocess
import sys
import time

WORKSPACE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(WORKSPACE, 'tests'))

from ros_helpers import calibrated_sim_session, cpu_seconds  # noqa: E402


def pids(pattern):
    out = subprocess.run(['pgrep', '-f', pattern], stdout=subprocess.PIPE).stdout.split()
    return [int(p) for p in out]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--seconds', type=float, default=60.0, help='wall seconds of recording')
    parser.add_argument('--speed', type=float, default=1.0, help='real_time_factor of the arena')
    args = parser.parse_args()
    with calibrated_sim_session('recorder_benchmark') as (rospy, launches, home, calibration):
        from std_srvs.srv import Trigger
        from tycho_msgs.msg import RecorderState
        bags = os.path.join(home, 'bags')
        os.makedirs(bags)
        states = []
        rospy.Subscriber('/recorder/state', RecorderState, states.append)
        launches.start('tycho_launchers', 'multi_camera.launch', camera='sim', fusion='builtin', record='true',
                       record_dir=bags, min_free_gb=0, calibration_dir=calibration,
                       real_time_factor=args.speed, **({'use_sim_time': 'true'} if args.speed != 1.0 else {}))
        rospy.wait_for_service('/recorder/start', 60)
        time.sleep(15.0)
        answer = rospy.ServiceProxy('/recorder/start', Trigger)()
        assert answer.success, answer.message
        watched = {'recorder node': pids('recorder_node'), 'summary recorder': pids('recorder_summary_record'),
                   'video recorder': pids('recorder_video_record'), 'compressors (3)': pids('compressor')}
        before = {k: sum(cpu_seconds(p) for p in v) for k, v in watched.items()}
        start = time.time()
        time.sleep(args.seconds)
        used = {k: sum(cpu_seconds(p) for p in v) - before[k] for k, v in watched.items()}
        elapsed = time.time() - start
        answer = rospy.ServiceProxy('/recorder/stop', Trigger)()
        assert answer.success, answer.message
        for name, seconds in used.items():
            print('%s: %.1f %% of one core' % (name, 100.0 * seconds / elapsed))
        for bag in states[-1].bags:
            print('%s: %.0f MB per minute of recording' % (os.path.basename(bag)[-11:],
                                                           os.path.getsize(bag) / 1e6 / elapsed * 60.0))


if __name__ == '__main__':
    main()
