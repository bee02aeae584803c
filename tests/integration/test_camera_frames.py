"""Each transformer puts its camera's pose from the calibration into tf2 (odom → camera_<i>, the optical
frame) and the calibration in force on its latched `calibration` topic, and follows a calibration file
that changes while it runs — refusing one that does not read."""
import os
import shutil

import numpy as np
import pytest
import yaml

from conftest import ORIGIN_ARG
from ros_helpers import log_lines, wait_for, wait_for_log
from tycho_common.camera_model import CameraModel
from tycho_common.files import write_atomically
from tycho_common.probe import TopicRecorder

pytestmark = pytest.mark.integration
CAMERAS = ('camera_0', 'camera_1', 'camera_2')


def looked_up(buffer, ros, frame):
    """(position, quaternion) of `frame` in odom from tf2, or None."""
    import tf2_ros
    try:
        t = buffer.lookup_transform('odom', frame, ros.Time(0)).transform
    except (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException):
        return None
    return (np.array([t.translation.x, t.translation.y, t.translation.z]),
            np.array([t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w]))


def same_pose(found, expected):
    return found is not None and np.allclose(found[0], expected[0], atol=1e-9) and (
        np.allclose(found[1], expected[1], atol=1e-9) or np.allclose(found[1], -expected[1], atol=1e-9))


def test_camera_frames_in_tf_follow_the_calibration_files(ros, launch, calibration_dir, tmp_path):
    import tf2_ros
    from tycho_msgs.msg import CalibrationFile
    directory = str(tmp_path / 'calibration')
    shutil.copytree(calibration_dir, directory)
    files = {c: os.path.join(directory, '%s_transformer.yaml' % c) for c in CAMERAS}
    poses = {c: CameraModel.from_values(yaml.safe_load(open(files[c]))['camera_pose']).pose_in_arena() for c in CAMERAS}
    buffer = tf2_ros.Buffer()
    tf2_ros.TransformListener(buffer)
    in_force = TopicRecorder(ros, {'/%s/calibration' % c: CalibrationFile for c in CAMERAS})
    process = launch.start('tycho_launchers', 'multi_camera.launch', camera='sim', fusion='none', robot_count=4,
                           calibration_dir=directory, arena_origin=ORIGIN_ARG)
    for camera in CAMERAS:
        wait_for(lambda: same_pose(looked_up(buffer, ros, camera), poses[camera]), 60, 'odom → %s in tf' % camera)
        wait_for_log(process.log_path, 'transformer /%s/: %s: the camera model' % (camera, files[camera]), 30)
    in_force.wait_for_all(30)
    for camera in CAMERAS:     # the transformer says which calibration it uses, on a latched topic
        first = in_force.get('/%s/calibration' % camera)[0]
        assert first.path == files[camera] and yaml.safe_load(first.yaml) == yaml.safe_load(open(files[camera]))

    # A new calibration of camera 1 (here: its camera 1 cm further along x): in tf without a restart.
    values = yaml.safe_load(open(files['camera_1']))
    values['camera_pose']['position'][0] += 0.01
    write_atomically(files['camera_1'], yaml.safe_dump(values))
    moved = (poses['camera_1'][0] + (0.01, 0.0, 0.0), poses['camera_1'][1])
    wait_for(lambda: same_pose(looked_up(buffer, ros, 'camera_1'), moved), 30, 'the new pose of camera_1 in tf')
    wait_for_log(process.log_path, '%s changed; now the camera model' % files['camera_1'], 30)
    wait_for(lambda: len(in_force.get('/camera_1/calibration')) == 2, 30, 'the new calibration of camera_1')
    assert yaml.safe_load(in_force.get('/camera_1/calibration')[1].yaml) == values
    start = len(log_lines(process.log_path))

    # One that does not read is refused, and the calibration in use is kept.
    values['camera_pose']['orientation'] = [0.0, 0.0, 0.0, 0.0]
    write_atomically(files['camera_1'], yaml.safe_dump(values))
    wait_for_log(process.log_path, '%s changed but is refused, the previous calibration is kept' % files['camera_1'],
                 30, start)
    assert same_pose(looked_up(buffer, ros, 'camera_1'), moved)
    assert all(same_pose(looked_up(buffer, ros, c), poses[c]) for c in ('camera_0', 'camera_2'))
    assert len(in_force.get('/camera_1/calibration')) == 2     # the refused one was never in force
