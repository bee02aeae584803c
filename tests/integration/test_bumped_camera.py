"""A camera bumped during the run (the simulator's camera_bumps): from then on it films from where it
was moved to, its poses through the old calibration off by just that; the consistency monitor says so
within seconds, with the offset and rotation, while the other cameras stay OK; recalibration.launch
then finds its new pose from the tags the other cameras place, and its poses are right again."""
import math
import os
import re
import shutil
import time

import cv2
import yaml

import numpy as np
import pytest

from conftest import ARENA_ORIGIN, ORIGIN_ARG
from ros_helpers import wait_for, wait_for_log
from tycho_common.camera_model import rotation_of
from tycho_common.odometry import tag_poses_message
from tycho_common.probe import SimClock, TopicRecorder
from tycho_monitor.consistency import fit_pair
from tycho_sim.evaluation import tag_pose_offsets, truth_by_stamp

pytestmark = pytest.mark.integration
ROBOTS = 20
# Camera 1 moved 5 mm along world x, −2 mm along y and turned 0.3° about the vertical.
BUMP_AT, SHIFT, YAW = 20.0, (0.005, -0.002, 0.0), math.radians(0.3)
END = BUMP_AT + 10.0
ALARM_WITHIN = 5.0         # s
COLLECT = 60.0             # s of moving robots for the recalibration
# Camera 1's per-camera p95 after it (m): the goal. Measured 0.24 mm (with the board, before the bump:
# 0.23 mm); most of its points come from camera 2, whose own calibration it takes on.
P95 = 0.7e-3


def poses_and_truths(recorded, camera, since, until):
    """(truths (n, 2), poses less truths (n, 2)) of `camera`'s poses stamped in [since, until)."""
    truths = truth_by_stamp({j: recorded['/sim/epuck_%d/ground_truth' % j] for j in range(ROBOTS)})
    return tag_pose_offsets(recorded['/%s/tag_poses' % camera], truths, since, until)


def error_at(fit, centre):
    """(offset (2,) m, rotation rad) a PairFit gives at `centre`."""
    local = np.asarray(centre) - fit.centre
    return fit.offset + fit.rotation * np.array([-local[1], local[0]]) + fit.scale * local, fit.rotation


def consistency(msg):
    """(stamp, [(camera, level, values)]) of the consistency monitor's statuses in a DiagnosticArray."""
    return msg.header.stamp.to_sec(), [(s.hardware_id, s.level, {kv.key: kv.value for kv in s.values})
                                       for s in msg.status if s.name.split(':')[0].endswith('consistency')]


def camera_pose(path):
    with open(path) as stream:
        pose = yaml.safe_load(stream)['camera_pose']
    return np.array(pose['position']), np.array(pose['orientation'])


def test_a_bumped_camera_is_noticed_and_recalibrated_from_the_robots(ros, launch, calibration_dir, tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PolygonStamped
    from nav_msgs.msg import Odometry
    from tycho_msgs.msg import TagPoses
    topics = {'/sim/epuck_%d/ground_truth' % j: Odometry for j in range(ROBOTS)}
    topics.update({'/camera_%d/tag_poses' % i: TagPoses for i in range(3)})
    topics.update({'/camera_%d/view' % i: PolygonStamped for i in range(3)})
    recorder = TopicRecorder(ros, topics)
    statuses = TopicRecorder(ros, {'/diagnostics': DiagnosticArray}, keep=consistency)
    clock = SimClock(ros)
    calibrations = str(tmp_path / 'calibration')     # the recalibration rewrites camera 1's file
    shutil.copytree(calibration_dir, calibrations)
    path = os.path.join(calibrations, 'camera_1_transformer.yaml')
    launch.start('tycho_launchers', 'multi_camera.launch', camera='sim', fusion='none', robot_count=ROBOTS,
                 calibration_dir=calibrations, arena_origin=ORIGIN_ARG, use_sim_time='true', real_time_factor=0.5,
                 camera_bumps='[[1,%g,%g,%g,%g,%g,0,0,0]]' % ((BUMP_AT,) + SHIFT + (YAW,)))
    try:
        clock.wait_until(END, timeout=END / 0.5 * 4 + 60)
        recalibration = launch.start('tycho_launchers', 'recalibration.launch', camera='camera_1',
                                     calibration_dir=calibrations, duration=COLLECT)
        # A second publisher of camera 0's poses (a bag played onto the live system), stamped far in the
        # future with every tag misplaced by 10 cm: refused, it neither moves the fit nor blocks camera 0.
        stray = ros.Publisher('/camera_0/tag_poses', TagPoses, queue_size=10)
        wait_for_log(recalibration.log_path, 'recalibrator: collecting', 120)
        refusals = ('recalibrator: camera_0 tag_poses: refused a message from /tycho_tests',
                    'recalibrator: camera_0 tag_poses: stamp 3600')
        wait_for(lambda: stray.publish(tag_poses_message(ros.Time.from_sec(clock.now() + 3600.0), 'odom',
                                                         [(j, 0.1, 0.1, 0.0) for j in range(ROBOTS)], [0.0] * 9))
                 or any(text in open(recalibration.log_path).read() for text in refusals), 60,
                 'the recalibrator refusing a stray publisher')
        deadline = time.time() + COLLECT / 0.5 * 4 + 60
        while recalibration.poll() is None and time.time() < deadline:
            time.sleep(0.5)
        with open(recalibration.log_path) as stream:
            log = stream.read()
        assert recalibration.returncode == 0, log[-3000:]
        # Camera 0's own poses were taken all along (a stray that spoke first would once have held its topic).
        progress = [line for line in log.splitlines() if re.search(r'recalibrator: [0-9]+ of %g s' % COLLECT, line)]
        assert progress and ' 0 of camera_0' not in progress[-1], progress
        print('\n'.join(line for line in log.splitlines() if 'recalibrator: wrote' in line))
        backups = [n for n in os.listdir(calibrations) if n.startswith('camera_1_transformer.yaml.')
                   and n.endswith('.bak')]
        assert len(backups) == 1, os.listdir(calibrations)
        # The transformer reloads the file within a second; then camera 1's poses are measured again.
        refitted = clock.now() + 2.0
        clock.wait_until(refitted + 10.0, timeout=12.0 / 0.5 * 4 + 30)
    finally:
        clock.stop()
    recorded, reports = recorder.stop(), statuses.stop()['/diagnostics']
    levels = {camera: [(t, level, values) for t, found in reports for c, level, values in found if c == camera]
              for camera in ('camera_0', 'camera_1', 'camera_2')}

    # What the bump did to each camera's poses, from the truth: through the old calibration, a camera
    # moved by d sees the tag plane moved by −d (in the arena frame, −d turned by the board's yaw) and
    # turned by its yaw, about the point under the camera (near the view's centre: the cameras tilt 2°).
    c, s = math.cos(-ARENA_ORIGIN[2]), math.sin(-ARENA_ORIGIN[2])
    expected = -np.array([c * SHIFT[0] - s * SHIFT[1], s * SHIFT[0] + c * SHIFT[1]])
    changes = {}
    for camera in ('camera_0', 'camera_1', 'camera_2'):
        outline = [(p.x, p.y) for p in recorded['/%s/view' % camera][-1].polygon.points]
        centre = np.mean(outline, axis=0)
        before = fit_pair(camera, 'truth', *poses_and_truths(recorded, camera, 5.0, BUMP_AT))
        after = fit_pair(camera, 'truth', *poses_and_truths(recorded, camera, BUMP_AT + 0.2, END))
        assert before.count > 500 and after.count > 500, camera
        (offset_0, turn_0), (offset_1, turn_1) = error_at(before, centre), error_at(after, centre)
        changes[camera] = (offset_1 - offset_0, turn_1 - turn_0)
        print('%s, from the truth: offset at its view centre %s mm, rotation %.3f° before the bump; %s mm, %.3f° after'
              % (camera, np.round(offset_0 * 1e3, 2), math.degrees(turn_0), np.round(offset_1 * 1e3, 2),
                 math.degrees(turn_1)))
    assert np.linalg.norm(changes['camera_1'][0] - expected) < 0.6e-3
    assert abs(abs(math.degrees(changes['camera_1'][1])) - 0.3) < 0.02
    for camera in ('camera_0', 'camera_2'):
        assert np.linalg.norm(changes[camera][0]) < 0.3e-3 and abs(math.degrees(changes[camera][1])) < 0.01

    # The monitor: no alarm before the bump, or ever for the others; camera 1 WARN within seconds, its
    # estimate what the truth shows.
    assert all(level == 0 for t, level, _ in levels['camera_1'] if t < BUMP_AT), levels['camera_1']
    for camera in ('camera_0', 'camera_2'):
        assert levels[camera] and all(level == 0 for _, level, _ in levels[camera]), levels[camera]
    alarm = min(t for t, level, _ in levels['camera_1'] if level >= 1 and t >= BUMP_AT)
    t, level, values = [entry for entry in levels['camera_1'] if entry[0] < END][-1]
    offset = np.array([float(v) for v in values['offset x, y (mm)'].split(',')]) * 1e-3
    rotation = math.radians(float(values['rotation (deg)']))
    print('camera_1 bumped at %.1f s: WARN at %.1f s; estimated offset %s mm, rotation %.3f°, up to %s mm where compared'
          % (BUMP_AT, alarm, np.round(offset * 1e3, 2), math.degrees(rotation), values['largest (mm)']))
    assert alarm - BUMP_AT <= ALARM_WITHIN and level == 1
    assert np.linalg.norm(offset - changes['camera_1'][0]) < 1e-3
    assert abs(math.degrees(rotation - changes['camera_1'][1])) < 0.05

    # The recalibration: the new pose is where the bump put the camera, as the old calibration saw it
    # before (moved by d in the arena frame, turned by the yaw), and camera 1's poses are right again.
    (old_centre, old_turn), (new_centre, new_turn) = camera_pose(os.path.join(calibrations, backups[0])), camera_pose(path)
    moved = np.array([c * SHIFT[0] - s * SHIFT[1], s * SHIFT[0] + c * SHIFT[1]])
    turned = math.degrees(np.linalg.norm(cv2.Rodrigues(rotation_of(new_turn) @ rotation_of(old_turn).T)[0]))
    where, off = poses_and_truths(recorded, 'camera_1', refitted, 1e9)
    errors = np.hypot(off[:, 0], off[:, 1])
    board = np.hypot(*poses_and_truths(recorded, 'camera_1', 5.0, BUMP_AT)[1].T)
    print('camera_1 recalibrated from the robots: moved %s mm, turned %.3f°; its poses since: p95 %.2f mm over %d, '
          'mean offset %s mm (calibrated with the board, before the bump: p95 %.2f mm)'
          % (np.round((new_centre - old_centre) * 1e3, 2), turned, np.percentile(errors, 95) * 1e3, len(errors),
             np.round(off.mean(axis=0) * 1e3, 2), np.percentile(board, 95) * 1e3))
    fit = fit_pair('camera_1', 'truth', where, off)
    print('camera_1 since, from the truth: offset %s mm at %s, rotation %.3f°, scale %.4f %%' % (
        np.round(fit.offset * 1e3, 2), np.round(fit.centre, 2), math.degrees(fit.rotation), fit.scale * 100))
    assert np.hypot(*fit.offset) < 2e-3 and abs(math.degrees(fit.rotation)) < 0.05     # the bumped truth
    assert np.linalg.norm((new_centre - old_centre)[:2] - moved) < 2e-3
    assert abs(turned - 0.3) < 0.05
    assert len(errors) > 500 and np.percentile(errors, 95) <= P95
    assert [level for t, level, _ in levels['camera_1']][-1] == 0
