"""The simulator node under roslaunch: six topics at 15 Hz, the right images and camera_info, and
ground truth for every robot."""
import os

import numpy as np
import pytest

from tycho_sim.arena import CONFIG_DIR
from tycho_sim.camera import load_camera_info
from tycho_common.probe import TopicRecorder, image_summary

pytestmark = pytest.mark.integration


def test_sim_publishes_cameras_and_ground_truth(ros, launch):
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import CameraInfo, Image
    cameras = ['camera_0', 'camera_1', 'camera_2']
    topics = {}
    for cam in cameras:
        topics['/%s/camera/image_rect_color' % cam] = Image
        topics['/%s/camera/camera_info' % cam] = CameraInfo
    for j in range(8):
        topics['/sim/epuck_%d/ground_truth' % j] = Odometry
    recorder = TopicRecorder(ros, topics, keep=lambda m: image_summary(m) if isinstance(m, Image) else m)
    # On simulated time: the stamps say 15 Hz whatever this machine's speed.
    launch.start('tycho_launchers', 'sim_arena.launch', robot_count=8, seed=5, use_sim_time='true',
                 real_time_factor=0.5)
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
        images = recorded['/%s/camera/image_rect_color' % cam]
        infos = recorded['/%s/camera/camera_info' % cam]
        expected = load_camera_info(os.path.join(CONFIG_DIR, '%s_calibration.yaml' % cam))
        image = images[-1]
        assert (image.width, image.height, image.encoding, image.step) == (1620, 1220, 'bgr8', 1620 * 3)
        assert image.data_length == 1620 * 1220 * 3 and image.header.frame_id == cam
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
        assert abs(truth.pose.pose.position.x) < 1.5 and abs(truth.pose.pose.position.y) < 1.5
