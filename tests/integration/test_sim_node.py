"""The simulator node under roslaunch: its cameras' topics at 15 Hz, the right images (a driver's raw
Bayer images, or image_proc's rectified ones drawn directly) and camera_info, and ground truth for
every robot."""
import os

import numpy as np
import pytest

from tycho_sim.arena import CONFIG_DIR
from tycho_sim.camera import load_camera_info
from tycho_common.probe import TopicRecorder, image_summary

pytestmark = pytest.mark.integration


# camera_output → (topic, encoding, bytes per pixel) of each image a camera publishes.
OUTPUTS = {'raw': [('image_raw', 'bayer_rggb8', 1)],
           'rectified': [('image_rect_color', 'bgr8', 3), ('image_rect', 'mono8', 1)]}


@pytest.mark.parametrize('output', sorted(OUTPUTS))
def test_sim_publishes_cameras_and_ground_truth(ros, launch, output):
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import CameraInfo, Image
    cameras = ['camera_0', 'camera_1', 'camera_2']
    topics = {}
    for cam in cameras:
        for topic, _, _ in OUTPUTS[output]:
            topics['/%s/camera/%s' % (cam, topic)] = Image
        topics['/%s/camera/camera_info' % cam] = CameraInfo
    for j in range(8):
        topics['/sim/epuck_%d/ground_truth' % j] = Odometry
    recorder = TopicRecorder(ros, topics, keep=lambda m: image_summary(m) if isinstance(m, Image) else m)
    # On simulated time: the stamps say 15 Hz whatever this machine's speed.
    launch.start('tycho_launchers', 'sim_arena.launch', robot_count=8, seed=5, use_sim_time='true',
                 real_time_factor=0.5, camera_output=output)
    recorder.wait_for_all(timeout=60)
    recorder.clear()
    recorder.wait_until(lambda m: all(len(v) >= 90 for v in m.values()), 120, '90 messages on every topic')
    recorded = recorder.stop()

    for topic in topics:
        stamps = [m.header.stamp.to_sec() for m in recorded[topic]]
        assert len(stamps) > 60, topic
        rate = (len(stamps) - 1) / (stamps[-1] - stamps[0])
        print('%s: %.2f Hz' % (topic, rate))
        assert 13.5 <= rate <= 16.5, (topic, rate)
    for cam in cameras:
        for topic, encoding, depth in OUTPUTS[output]:
            image = recorded['/%s/camera/%s' % (cam, topic)][-1]
            assert (image.width, image.height, image.encoding, image.step) == (1620, 1220, encoding, 1620 * depth)
            assert image.data_length == 1620 * 1220 * depth and image.header.frame_id == cam
        infos = recorded['/%s/camera/camera_info' % cam]
        expected = load_camera_info(os.path.join(CONFIG_DIR, '%s_calibration.yaml' % cam))
        assert any(expected['D']), 'the simulated cameras have lenses that distort'
        info = infos[-1]
        assert (info.width, info.height, info.header.frame_id) == (1620, 1220, cam)
        assert np.allclose(info.K, expected['K']) and np.allclose(info.P, expected['P'])
        assert np.allclose(info.D, expected['D']) and info.distortion_model == expected['distortion_model']
    # All cameras share each capture time.
    stamp_sets = [{m.header.stamp for m in recorded['/%s/camera/camera_info' % cam]} for cam in cameras]
    assert len(stamp_sets[0] & stamp_sets[1] & stamp_sets[2]) > 60
    for j in range(8):
        truth = recorded['/sim/epuck_%d/ground_truth' % j][-1]
        assert truth.header.frame_id == 'odom' and truth.child_frame_id == 'base_link_%d' % j
        # Inside the 3 × 3 m area, in the board's frame (3 cm off centre, turned 2.9°).
        assert abs(truth.pose.pose.position.x) < 1.6 and abs(truth.pose.pose.position.y) < 1.6


def test_a_camera_is_calibrated_through_set_camera_info_as_a_driver_is(ros, launch, tmp_path):
    """Uncalibrated at first (no file in camera_info_dir): image_proc then does not rectify; COMMIT's
    service call stores the calibration atomically, the camera publishes it and image_proc rectifies;
    an unusable calibration is refused with the reason and changes nothing."""
    from sensor_msgs.msg import CameraInfo, Image
    from sensor_msgs.srv import SetCameraInfo
    from tycho_sim.messages import camera_info_message
    info_topic, rect_topic = '/camera_0/camera/camera_info', '/camera_0/camera/image_rect'
    recorder = TopicRecorder(ros, {info_topic: CameraInfo, rect_topic: Image}, keep=lambda m: (
        image_summary(m) if isinstance(m, Image) else m))
    launch.start('tycho_launchers', 'multi_camera.launch', camera='sim', fusion='none', robot_count=2,
                 sim_camera_info_dir=str(tmp_path), use_sim_time='true', real_time_factor=0.5)
    recorder.wait_until(lambda m: len(m[info_topic]) >= 30, 90, 'camera_info of camera 0')
    assert all(v == 0.0 for v in recorded_last(recorder, info_topic).K)
    assert not recorder.get(rect_topic), 'image_proc rectified with an uncalibrated camera_info'

    truth = load_camera_info(os.path.join(CONFIG_DIR, 'camera_0_calibration.yaml'))
    ros.wait_for_service('/camera_0/camera/set_camera_info', 30)
    set_info = ros.ServiceProxy('/camera_0/camera/set_camera_info', SetCameraInfo)
    bad = camera_info_message(dict(truth, K=[0.0] * 9), ros.Time(0), 'camera_0')
    answer = set_info(bad)
    assert not answer.success and 'focal' in answer.status_message
    assert os.listdir(str(tmp_path)) == []

    answer = set_info(camera_info_message(truth, ros.Time(0), 'camera_0'))
    assert answer.success, answer.status_message
    assert load_camera_info(str(tmp_path / 'camera_0_calibration.yaml'))['K'] == truth['K']
    recorder.wait_until(lambda m: m[info_topic][-1].K[0] > 0 and m[rect_topic], 60,
                        'the calibrated camera_info and image_proc\'s rectified image')
    assert list(recorded_last(recorder, info_topic).D) == truth['D']


def recorded_last(recorder, topic):
    return recorder.get(topic)[-1]


def test_the_tracker_fed_by_image_proc_processes_every_frame(ros, launch, calibration_dir):
    """Raw frames → image_proc (C++) → tracker: each frame a camera sent comes out of its tracker, in
    order (on simulated time at a third of real time: nothing is dropped for want of CPU)."""
    from sensor_msgs.msg import CameraInfo
    from tycho_msgs.msg import MarkerCorners
    topics = {'/camera_%d/camera/camera_info' % i: CameraInfo for i in range(3)}
    topics.update({'/camera_%d/tracker/marker_corners' % i: MarkerCorners for i in range(3)})
    recorder = TopicRecorder(ros, topics)
    launch.start('tycho_launchers', 'multi_camera.launch', camera='sim', fusion='none', robot_count=10,
                 calibration_dir=calibration_dir, use_sim_time='true', real_time_factor=0.3)
    recorder.wait_until(lambda m: all(m['/camera_%d/tracker/marker_corners' % i] for i in range(3)), 90,
                        'every tracker')
    recorder.wait_until(lambda m: all(len(m['/camera_%d/tracker/marker_corners' % i]) >= 120 for i in range(3)),
                        240, '120 frames from every tracker')
    recorded = recorder.stop()
    for i in range(3):
        tracked = [m.header.stamp for m in recorded['/camera_%d/tracker/marker_corners' % i]]
        sent = [m.header.stamp for m in recorded['/camera_%d/camera/camera_info' % i]
                if tracked[0] <= m.header.stamp <= tracked[-1]]
        assert tracked == sorted(tracked) and len(set(tracked)) == len(tracked)
        missing = sorted(set(sent) - set(tracked))
        print('camera_%d: %d frames sent, %d tracked, %d missing' % (i, len(sent), len(tracked), len(missing)))
        assert not missing, 'camera_%d: frames sent but not tracked: %s' % (i, [s.to_sec() for s in missing[:5]])
