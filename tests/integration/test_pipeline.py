"""The per-camera pipeline on the simulated arena under roslaunch: calibration, then tracking
accuracy against ground truth."""
import math
import os

import numpy as np
import pytest
import yaml

from conftest import ARENA_ORIGIN, ORIGIN_ARG
from tycho_common.camera_model import CameraModel
from tycho_common.probe import TopicRecorder
from tycho_sim.arena import load_layout, transformer_calibration_for
from tycho_sim.evaluation import camera_errors, detection_tally, p95, truth_by_stamp
from tycho_sim.world import TAG_HEIGHT, arena_to_world, marker_corners_world
from tycho_common.params import read_params
from tycho_common.positions import frame_of_message
from tycho_tracker.regions import frames_to_find
from tycho_tracker.tracker import DEFAULTS
from tycho_transformer.calibration import read_calibration_file
from tycho_transformer.transformer import TRANSFORMER_PARAMS, FrameTransformer, camera_geometry

pytestmark = pytest.mark.integration

CAMERAS = ('camera_0', 'camera_1', 'camera_2')
ROBOTS = 20
ENTRY_BOUND = frames_to_find(DEFAULTS['search_bands'])   # frames to find a new tag, with the launch files' bands


def test_calibration_writes_the_three_files_and_matches_the_true_geometry(calibration_dir):
    _, cameras = load_layout()
    for camera in cameras:
        path = os.path.join(calibration_dir, '%s_transformer.yaml' % camera.name)
        assert os.path.exists(path), path
        fitted = yaml.safe_load(open(path))
        # The original's keys: the similarity a perfect board calibration fits.
        truth = transformer_calibration_for(camera, ARENA_ORIGIN)
        angle_error = math.degrees(abs(math.remainder(fitted['angular_offset'] - truth['angular_offset'],
                                                      2 * math.pi)))
        scale_error = abs(fitted['scale_factor'] / truth['scale_factor'] - 1)
        # The camera's pose, against the simulator's tilted camera.
        model, true_model = CameraModel.from_values(fitted['camera_pose']), camera.model_in_arena(ARENA_ORIGIN, TAG_HEIGHT)
        position_error = np.linalg.norm(model.centre - true_model.centre)
        turn = math.degrees(math.acos(min(1.0, (np.trace(model.rotation @ true_model.rotation.T) - 1) / 2)))
        print('%s: similarity angle error %.4f deg, scale error %.4f %%; camera pose %.2f mm and %.4f deg off '
              '(fit: %s)' % (camera.name, angle_error, scale_error * 100, position_error * 1e3, turn,
                             fitted['camera_pose']['fit']))
        assert angle_error < 0.1 and scale_error < 0.001
        assert position_error < 2e-3 and turn < 0.05


def transformer_of(calibration_file):
    """The transformer's computation with the launch files' parameters and this calibration."""
    params = read_params(TRANSFORMER_PARAMS, lambda name, default: default)
    values, source = read_calibration_file(calibration_file)
    return FrameTransformer(params, camera_geometry(values, source, params))


@pytest.mark.parametrize('realism', ['clean', 'default'])
def test_every_tag_in_view_is_reported_accurately(calibration_dir, ros, launch, realism):
    from nav_msgs.msg import Odometry
    from tycho_msgs.msg import MarkerCorners
    topics = {'/sim/epuck_%d/ground_truth' % j: Odometry for j in range(ROBOTS)}
    for cam in CAMERAS:
        topics['/%s/tracker/marker_corners' % cam] = MarkerCorners
        topics.update({'/%s/epuck_%d/odom' % (cam, j): Odometry for j in range(50)})
    recorder = TopicRecorder(ros, topics)
    # On simulated time at half speed: every camera's frames are tracked also on a slower machine.
    launch.start('tycho_launchers', 'multi_camera.launch', camera='sim', realism=realism, fusion='none',
                 calibration_dir=calibration_dir, arena_origin=ORIGIN_ARG, robot_count=ROBOTS, seed=11,
                 use_sim_time='true', real_time_factor=0.5)
    recorder.wait_until(lambda m: all(m['/%s/tracker/marker_corners' % c] for c in CAMERAS), 90,
                        'the three trackers')
    recorder.wait_connected(30)
    recorder.clear()
    # 20 s of frames from every camera.
    recorder.wait_until(lambda m: all(len(m['/%s/tracker/marker_corners' % c]) >= 300 for c in CAMERAS), 180,
                        '300 frames from every tracker')
    recorded = recorder.stop()

    truths = truth_by_stamp({j: recorded['/sim/epuck_%d/ground_truth' % j] for j in range(ROBOTS)})
    truths = {stamp: tags for stamp, tags in truths.items() if len(tags) == ROBOTS}
    _, cameras = load_layout()
    for camera in cameras:
        odom = {j: recorded['/%s/epuck_%d/odom' % (camera.name, j)] for j in range(50)}
        published = {}
        for j, msgs in odom.items():
            for m in msgs:
                published.setdefault(m.header.stamp, set()).add(j)
        # Positions and odometry travel on separate connections: leave out the frames at either end,
        # whose odometry may have arrived before the recording was cleared or after it stopped.
        frames = [frame_of_message(m)[0] for m in recorded['/%s/tracker/marker_corners' % camera.name]][10:-10]
        reports = [(ros.Time(frame.secs, frame.nsecs), set(frame.ids.tolist())) for frame in frames]
        transformer = transformer_of(os.path.join(calibration_dir, '%s_transformer.yaml' % camera.name))
        held, previous = 0, set()
        for frame, (stamp, seen) in zip(frames, reports):
            if stamp not in truths:
                continue
            # The detector also decodes patterns inside tags as other IDs, misreads a tag now and then as
            # one also in view, and finds markers with a corner just beyond the image's edge: the
            # transformer refuses those (its checks of each frame). It holds a tag back in the first
            # frame it enters the view (confirmation: two of three frames); from the second on it
            # publishes every tag that passed the checks.
            checked = {pose.tag_id for pose in transformer.checked_poses(frame, (camera.width, camera.height))[0]}
            tags, out = checked & set(truths[stamp]), published.get(stamp, set())
            assert out <= tags, 'published, not a tag the tracker saw: %s' % (out - tags)
            assert tags & previous <= out, 'tracked twice, not published: %s' % ((tags & previous) - out)
            held += len(tags - out)
            previous = tags
        # A tag entering the view is found by its ENTRY_BOUND-th frame in view (the region search's
        # bound, tested in tests/unit/test_regions.py): it counts as in view from that frame on.
        expected, found, missed = detection_tally(camera, reports, truths, ARENA_ORIGIN, ENTRY_BOUND - 1)
        positions, yaws, unmatched = camera_errors(odom, truths)
        rate = found / float(max(expected, 1))
        missed = ['%s tag %d at %s' % (camera.name, j, camera.project(marker_corners_world(
            *arena_to_world(*truths[stamp][j], ARENA_ORIGIN))).mean(axis=0).round(1)) for stamp, j in missed]
        print('%s %s: %d frames, detection rate %.3f, %d detections held back on entry, position error p95 '
              '%.2f mm (max %.2f), yaw error p95 %.2f deg (max %.2f)' % (
                  realism, camera.name, len(frames), rate, held, p95(positions) * 1e3, positions.max() * 1e3,
                  math.degrees(p95(yaws)), math.degrees(yaws.max())))
        if missed:
            print('  missed: %s' % '; '.join(missed[:10]))
        assert len(frames) > 30 and unmatched == 0
        # The camera model (the similarity: centimetres on tilted cameras); measured 0.18-0.33 mm.
        assert p95(positions) <= 0.5e-3
        # Through the Bayer mosaic and image_proc's demosaicing and resampling a 2.7 px cell now and then
        # reads wrong, even on clean images: the tracker's pattern test finds those tags (misses print
        # above). Measured: yaw p95 0.24-0.47 deg, detection 0.998-1.000.
        assert math.degrees(p95(yaws)) <= 0.6
        assert rate > 0.97
