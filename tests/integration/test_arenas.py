"""Arenas other than the shipped three cameras, from their arena descriptions alone: five cameras (the
centre one, then a side one, lost for 20 s each; compared with the shipped three on the same robots)
and one camera (a table arena, with the ArUco analysis of a recorded bag), each calibrated by
transformer_calibration.launch, tracked by multi_camera.launch with the built-in fusion on simulated
time."""
import math
import os
import subprocess

import numpy as np
import pytest
import rospkg

from conftest import ORIGIN_ARG
from ros_helpers import clear_parameters, forget_dead_nodes
from tycho_common.arena import camera_names, load_arena
from tycho_common.probe import SimClock, TopicRecorder
from tycho_common.processes import Launches
from tycho_sim.evaluation import TruthTrack, fused_errors, rmse

pytestmark = pytest.mark.integration
CONFIG = os.path.join(rospkg.RosPack().get_path('tycho_launchers'), 'config')
THREE, FIVE, ONE = (os.path.join(CONFIG, name) for name in ('arena.yaml', 'arena_5.yaml', 'arena_1.yaml'))
# The seconds (simulated) over which five cameras are compared with three: every camera on, after the
# start-up (tracks confirmed, the first frames' velocities settled).
COMPARED = (3.0, 14.5)
# The shipped arena's bound on the realistic chain (test_fusion.py), for one camera.
THREE_CAMERA_RMSE = 0.7e-3


def calibrate(roscore, ros, ros_home, tmp_path_factory, arena, **args):
    """transformer_calibration.launch on the simulated `arena`: the directory of its calibrations."""
    directory = str(tmp_path_factory.mktemp('calibration_' + os.path.basename(arena).split('.')[0]))
    launches = Launches(roscore, ros_home)
    process = launches.start('tycho_launchers', 'transformer_calibration.launch', camera='sim', arena=arena,
                             calibration_dir=directory, arena_origin=ORIGIN_ARG, **args)
    try:
        status = process.wait(900)
    except subprocess.TimeoutExpired:
        pytest.fail('transformer_calibration.launch did not end by itself; see %s' % process.log_path)
    finally:
        launches.stop_all()
        clear_parameters(ros)
    names = camera_names(load_arena(arena))
    missing = [n for n in names if not os.path.exists(os.path.join(directory, n + '_transformer.yaml'))]
    assert status == 0 and not missing, 'no calibration of %s; see %s' % (missing, process.log_path)
    return directory


def track(ros, launch, arena, calibration, robots, until, real_time_factor, **args):
    """multi_camera.launch with `arena` until simulated second `until`: {topic: [messages]}, truths."""
    from nav_msgs.msg import Odometry
    from tycho_msgs.msg import TagPoses
    names = camera_names(load_arena(arena))
    topics = {'/sim/epuck_%d/ground_truth' % j: Odometry for j in range(robots)}
    topics.update({'/epuck_%d/odometry/filtered' % j: Odometry for j in range(50)})
    topics.update({'/%s/tag_poses' % name: TagPoses for name in names})
    recorder = TopicRecorder(ros, topics)
    clock = SimClock(ros)
    launch.start('tycho_launchers', 'multi_camera.launch', camera='sim', fusion='builtin', arena=arena,
                 robot_count=robots, calibration_dir=calibration, arena_origin=ORIGIN_ARG, use_sim_time='true',
                 real_time_factor=real_time_factor, **args)
    recorder.wait_until(lambda m: all(m['/epuck_%d/odometry/filtered' % j] for j in range(robots)), 180,
                        'fused output for every robot')
    try:
        clock.wait_until(until, timeout=(until - clock.now()) / real_time_factor * 4 + 60)
    finally:
        clock.stop()
    recorded = recorder.stop()
    for name in names:
        assert recorded['/%s/tag_poses' % name], 'nothing from camera %s' % name
    assert all(not recorded['/epuck_%d/odometry/filtered' % j] for j in range(robots, 50)), 'a tag in no robot'
    return recorded, {j: TruthTrack(recorded['/sim/epuck_%d/ground_truth' % j]) for j in range(robots)}


@pytest.fixture(scope='module')
def five_calibrated(roscore, ros, ros_home, tmp_path_factory):
    return calibrate(roscore, ros, ros_home, tmp_path_factory, FIVE, real_time_factor=0.5)


def test_five_cameras_track_as_well_as_three_and_lose_any_one(ros, launch, five_calibrated, calibration_dir):
    robots, seed = 20, 5
    # The centre camera, which sees the whole area, off for 20 s: the side cameras alone. Then a side
    # camera off for 20 s: its quarter seen by the centre camera alone.
    outages = [(0, 15.0, 35.0), (1, 38.0, 58.0)]
    recorded, tracks = track(ros, launch, FIVE, five_calibrated, robots, 61.0, 0.3, seed=seed,
                             camera_outages=str([list(o) for o in outages]))
    five, worst = [], {}
    for j in range(robots):
        errors = fused_errors(recorded['/epuck_%d/odometry/filtered' % j], tracks[j])
        assert len(errors) > 15 * 15, j
        five += [e[1] for e in errors if COMPARED[0] <= e[0] <= COMPARED[1]]
        for camera, start, end in outages:
            during = [e for e in errors if start + 0.5 <= e[0] <= end]
            worst[camera] = max([worst.get(camera, (0.0, 0.0, 0.0))] + during, key=lambda e: e[1])
            stale = [m for m in recorded['/epuck_%d/odometry/filtered' % j]
                     if start + 0.5 <= m.header.stamp.to_sec() <= end and m.pose.covariance[0] > 1e-4]
            assert not stale, 'tag %d held (stale) while camera %d was out: another camera sees it' % (j, camera)
    # The shipped three cameras on the same robots (same seed and area), scored over the same seconds.
    launch.stop_all()
    clear_parameters(ros)
    forget_dead_nodes(ros)
    recorded, tracks = track(ros, launch, THREE, calibration_dir, robots, COMPARED[1] + 0.5, 0.3, seed=seed)
    three = [e[1] for j in range(robots) for e in fused_errors(recorded['/epuck_%d/odometry/filtered' % j], tracks[j])
             if COMPARED[0] <= e[0] <= COMPARED[1]]
    print('fused position RMSE over %g-%g s: five cameras %.2f mm (p95 %.2f), three cameras %.2f mm (p95 %.2f); '
          'worst error of five with camera 0 (centre) out for 20 s: %.2f mm at %.1f s, with camera 1 out: %.2f mm '
          'at %.1f s' % (COMPARED[0], COMPARED[1], rmse(five) * 1e3, np.percentile(five, 95) * 1e3, rmse(three) * 1e3,
                         np.percentile(three, 95) * 1e3, worst[0][1] * 1e3, worst[0][0], worst[1][1] * 1e3, worst[1][0]))
    assert len(three) > 0.8 * len(five)
    assert rmse(five) <= rmse(three)
    assert all(error <= 10e-3 for _, error, _ in worst.values()), worst


@pytest.fixture(scope='module')
def one_calibrated(roscore, ros, ros_home, tmp_path_factory):
    return calibrate(roscore, ros, ros_home, tmp_path_factory, ONE, robot_count=6)


def test_one_camera_tracks_and_its_bags_are_analysed(ros, launch, one_calibrated, tmp_path):
    robots = 6
    recorded, tracks = track(ros, launch, ONE, one_calibrated, robots, 25.0, 0.5, record='false')
    positions, yaws = [], []
    for j in range(robots):
        errors = fused_errors(recorded['/epuck_%d/odometry/filtered' % j], tracks[j])
        assert len(errors) > 10 * 15, j
        positions += [e[1] for e in errors]
        yaws += [e[2] for e in errors]
    print('one camera: fused position RMSE %.2f mm, max %.2f mm, yaw RMSE %.2f deg'
          % (rmse(positions) * 1e3, max(positions) * 1e3, math.degrees(rmse(yaws))))
    assert rmse(positions) <= THREE_CAMERA_RMSE and max(positions) <= 5e-3
    # The ArUco analysis of a bag of this arena: its one camera, found in the bag.
    bags = tmp_path / 'bags'
    recording = launch.start('tycho_launchers', 'aruco_record.launch', duration=4, output_dir=str(bags), prefix='table')
    assert recording.wait(120) == 0, recording.log_path
    out = subprocess.run(['rosrun', 'tycho_aruco', 'aruco_analysis.py', str(bags), '--tags', '8'],
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True, timeout=300)
    assert out.returncode == 0, out.stdout
    line = [text for text in out.stdout.splitlines() if text.startswith('[1/1] table')][0]
    frames = int(line.split('frames table ')[1].split(';')[0].split(',')[0])
    assert frames >= 30, line
    assert 'Tags by detection rate' in out.stdout
