#!/usr/bin/env python3
"""Accuracy of the fusion on recorded camera poses, with ROS in the loop, so that a change of the
fusion is judged on the same measurements every time.

1. Recording (once per seed, robots, length and calibration; kept in --cache): the simulated arena
   with its trackers and transformers (multi_camera.launch camera:=sim fusion:=none) on simulated time
   at a quarter of real time, so that every frame is processed; rosbag record of every camera's
   tag_poses, view and per-tag odom, and of the ground truth. The cameras are calibrated with the
   board (--calibration board, as a lab does) or given the simulator's true poses (truth: the fusion
   judged on measurements without calibration errors).
2. Replay: the fusion alone (builtin: tycho_fusion with --config; robot_localization: the launch
   tree's filters (tycho_launchers.pipelines) with --config, where it is installed), `rosbag play --clock` at real time,
   every fused pose recorded and scored against the ground truth at its stamp: position RMSE, p95,
   max, share above 3 mm, yaw RMSE; overall and split by what the robot was doing — moving, stopped,
   or stopping/starting (tycho_sim.evaluation.motion_phases).

    tools/ws-env python3 tests/benchmarks/fusion_replay.py [--fusion builtin|robot_localization]
        [--config YAML] [--calibration board|truth] [--seed 0] [--robots 20] [--seconds 60] [--cache DIR]
"""
import argparse
import hashlib
import inspect
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

WORKSPACE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(WORKSPACE, 'tests'))
from ros_helpers import calibrated_sim_session  # noqa: E402

CONFIG_DIR = os.path.join(WORKSPACE, 'src', 'tycho_launchers', 'config')
FAR = 3e-3             # m: the share of outputs farther than this is reported


def cameras():
    from tycho_common.arena import camera_names, load_arena
    return camera_names(load_arena())


def record(path, robots, seconds, seed, calibration_kind):
    """Runs the simulated pipeline without fusion and records what a fusion reads, and the truth."""
    with calibrated_sim_session('fusion_replay_recorder', calibration_kind) as (rospy, launches, home, calibration):
        topics = ['/%s/%s' % (name, topic) for name in cameras() for topic in ('tag_poses', 'view')]
        topics += ['/%s/epuck_%d/odom' % (name, j) for name in cameras() for j in range(robots)]
        topics += ['/sim/epuck_%d/ground_truth' % j for j in range(robots)]
        launches.start('tycho_launchers', 'multi_camera.launch', camera='sim', fusion='none', robot_count=robots,
                       seed=seed, calibration_dir=calibration, use_sim_time='true', real_time_factor=0.25)
        from tycho_common.probe import SimClock
        clock = SimClock(rospy)
        clock.wait_until(1e-9, timeout=300)                  # simulated time is on: the bag is stamped with it
        partial = path[:-len('.bag')] + '.part.bag'          # rosbag record's name while it records
        recorder = subprocess.Popen(['rosbag', 'record', '-q', '-O', partial] + topics,
                                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        clock.wait_until(clock.now() + seconds + 5.0, timeout=8 * seconds + 300)
        clock.stop()
        recorder.send_signal(2)
        recorder.wait(60)
    os.replace(partial, path)


def fusion_launch(fusion, config, robots, directory):
    """A launch file of the fusion alone, reading the recorded topics (re-processing's)."""
    import yaml
    from tycho_recorder.refusion import fusion_launch_xml
    with open(config) as stream:
        settings = yaml.safe_load(stream)
    path = os.path.join(directory, 'fusion.launch')
    with open(path, 'w') as stream:
        stream.write(fusion_launch_xml(fusion, settings, cameras(), range(robots)))
    return path


def wait_subscribed(topic, timeout):
    """Until the master lists a subscriber of `topic` (the fusion is up)."""
    import rosgraph
    deadline = time.time() + timeout
    while not dict(rosgraph.Master('/fusion_replay').getSystemState()[1]).get(topic):
        if time.time() > deadline:
            raise RuntimeError('nothing subscribed to %s within %g s' % (topic, timeout))
        time.sleep(0.2)


def replay(bag, fusion, config, robots):
    """{tag: [fused Odometry]} and {tag: [truth Odometry]} of one play of `bag` into the fusion."""
    import rospy
    from nav_msgs.msg import Odometry
    from tycho_common.probe import TopicRecorder
    from tycho_common.processes import Launches, start_roscore, stop_group
    with tempfile.TemporaryDirectory(prefix='tycho-replay-') as home:
        core, env = start_roscore(home)
        try:
            rospy.init_node('fusion_replay', anonymous=True, disable_signals=True)
            topics = {'/epuck_%d/odometry/filtered' % j: Odometry for j in range(robots)}
            topics.update({'/sim/epuck_%d/ground_truth' % j: Odometry for j in range(robots)})
            recorder = TopicRecorder(rospy, topics)
            launches = Launches(env, home)
            launches.start(None, fusion_launch(fusion, config, robots, home))
            last = cameras()[-1]
            wait_subscribed('/%s/tag_poses' % last if fusion == 'builtin' else '/%s/epuck_%d/odom' % (last, robots - 1),
                            120)
            subprocess.run(['rosbag', 'play', '--clock', '-q', bag], env=env, check=True, stdin=subprocess.DEVNULL,
                           stdout=subprocess.DEVNULL)
            recorded = recorder.stop()
            launches.stop_all()
        finally:
            stop_group(core)
    fused = {j: recorded['/epuck_%d/odometry/filtered' % j] for j in range(robots)}
    truth = {j: recorded['/sim/epuck_%d/ground_truth' % j] for j in range(robots)}
    return fused, truth


def score(fused, truth):
    from tycho_sim.evaluation import TruthTrack, fused_errors, motion_phases
    rows = {}
    for j, messages in fused.items():
        if len(truth[j]) < 2:
            continue
        track = TruthTrack(truth[j])
        errors = fused_errors(messages, track)
        for (stamp, position, yaw), phase in zip(errors, motion_phases(track, [e[0] for e in errors])):
            for key in ('all', phase):
                rows.setdefault(key, []).append((position, yaw))
    for key in ('all', 'moving', 'stopping/starting', 'stopped'):
        values = np.array(rows.get(key, []))
        if not len(values):
            continue
        position, yaw = values[:, 0] * 1e3, np.degrees(values[:, 1])
        print('  %-18s %6d outputs: position RMSE %.3f mm, p95 %.2f mm, max %.2f mm, %.2f %% above %g mm; '
              'yaw RMSE %.3f°' % (key, len(values), math.sqrt(np.mean(position ** 2)), np.percentile(position, 95),
                                   position.max(), 100.0 * np.mean(position > FAR * 1e3), FAR * 1e3,
                                   math.sqrt(np.mean(yaw ** 2))))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--fusion', choices=('builtin', 'robot_localization'), default='builtin')
    parser.add_argument('--config', default=None, help='the fusion\'s YAML (default: multi_camera.launch\'s for it)')
    parser.add_argument('--calibration', choices=('board', 'truth'), default='board',
                        help='the recorded cameras\' calibration: the board\'s, or the simulator\'s true poses')
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--robots', type=int, default=20)
    parser.add_argument('--seconds', type=float, default=60.0)
    parser.add_argument('--cache', default=os.path.expanduser('~/.cache/tycho/fusion_replay'))
    args = parser.parse_args()
    config = args.config or os.path.join(CONFIG_DIR, 'ukf_tycho_absolute.yaml')   # multi_camera.launch's
    os.makedirs(args.cache, exist_ok=True)
    from tycho_sim.world import RandomWalk
    motion = hashlib.sha1(inspect.getsource(RandomWalk).encode()).hexdigest()[:8]   # a new motion, a new recording
    suffix = '-truth' if args.calibration == 'truth' else ''
    bag = os.path.join(args.cache, 'seed%d-%drobots-%gs-%s%s.bag' % (args.seed, args.robots, args.seconds, motion, suffix))
    if not os.path.exists(bag):
        print('recording %s (%g simulated s at a quarter of real time) …' % (bag, args.seconds))
        record(bag, args.robots, args.seconds, args.seed, args.calibration)
        # The recording was a rospy node; the replay needs a fresh one, with its own master.
        os.execv(sys.executable, [sys.executable] + sys.argv)
    fused, truth = replay(bag, args.fusion, config, args.robots)
    print('%s fusion, %s, on %s:' % (args.fusion, os.path.basename(config), os.path.basename(bag)))
    score(fused, truth)


if __name__ == '__main__':
    main()
