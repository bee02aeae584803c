"""Malformed positions_stamped messages and unconvertible images leave the tracker and transformer
alive and publishing correctly afterwards."""
import os

import numpy as np
import pytest

from tycho_common.probe import TopicRecorder
from tycho_common import aruco
from tycho_common.positions import frame_of_message
from ros_helpers import (EXAMPLE_CALIBRATION, EXAMPLE_MESSAGE, image_message, log_lines, publish_until, wait_for,
                         wait_for_log, wait_for_subscribers)

pytestmark = pytest.mark.integration
HERE = os.path.dirname(os.path.abspath(__file__))


def test_nodes_survive_bad_input(ros, launch, tmp_path):
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import Image
    from std_msgs.msg import MultiArrayDimension, MultiArrayLayout, UInt32MultiArray
    from tycho_msgs.msg import MarkerCorners
    (tmp_path / 'camera_0_transformer.yaml').write_text(EXAMPLE_CALIBRATION)
    process = launch.start(None, os.path.join(HERE, 'launch', 'one_camera.launch'), calibration_dir=str(tmp_path))
    positions = ros.Publisher('/camera_0/tracker/positions_stamped', UInt32MultiArray, queue_size=10)
    wait_for_subscribers(positions)
    # A stray publisher speaks first (to the transformer, the topic's only subscriber yet), stamped a
    # day ahead, then stays connected and silent: it does not hold the topic against the tracker's (here
    # the test's) usable messages.
    import rosgraph
    from hostile import ScriptedPublisher, serialised
    ahead = UInt32MultiArray(data=[ros.Time.now().secs + 86400, 0] + EXAMPLE_MESSAGE)
    stray = ScriptedPublisher(rosgraph.get_master_uri(), '/camera_0/tracker/positions_stamped', UInt32MultiArray._type,
                              UInt32MultiArray._md5sum, [serialised(ahead)], caller_id='/stray')
    stray.wait_sending()
    wait_for_log(process.log_path, 'ahead of this node\'s clock', 20)
    recorder = TopicRecorder(ros, {'/camera_0/epuck_7/odom': Odometry,
                                   '/camera_0/tracker/positions_stamped': UInt32MultiArray,
                                   '/camera_0/tracker/marker_corners': MarkerCorners})
    images = ros.Publisher('/camera_0/camera/image_rect', Image, queue_size=10)
    wait_for_subscribers(images)
    recorder.wait_connected(30)

    # The transformer: an ID outside the dictionary (a usable message: it takes the topic from the
    # stray), wrong lengths, a foreign layout; then a good message.
    now = ros.Time.now()
    for bad in ([now.secs, 2, 60] + EXAMPLE_MESSAGE[1:], [1], [1, 2, 3], [1, 2] + EXAMPLE_MESSAGE[:-1]):
        positions.publish(UInt32MultiArray(data=bad))
    foreign = MultiArrayLayout(dim=[MultiArrayDimension(label='pixels', size=9, stride=9)])
    positions.publish(UInt32MultiArray(layout=foreign, data=[1, 2] + EXAMPLE_MESSAGE))
    positions.publish(UInt32MultiArray(data=[now.secs, 5] + EXAMPLE_MESSAGE))
    recorder.wait_until(lambda m: m['/camera_0/epuck_7/odom'], 20, 'the transformer output')
    stray.close()
    (odom,) = recorder.snapshot()['/camera_0/epuck_7/odom']
    assert (odom.header.stamp.secs, odom.header.stamp.nsecs) == (now.secs, 5)
    assert (odom.pose.pose.position.x, odom.pose.pose.position.y) == pytest.approx((-0.039203, 0.004938), abs=1e-6)
    assert odom.header.frame_id == 'odom' and odom.child_frame_id == 'base_link_7'
    # The camera's own precision: at 2 mm/px, top_edge yaw, the corner noise measured from its one marker
    # (whole-pixel corners).
    from tycho_transformer.transform import Calibration, CornerNoise, measurement_covariance, pose_covariance
    noise = CornerNoise(subpixel=False)
    noise.add(now.to_sec(), np.reshape(EXAMPLE_MESSAGE[1:], (1, 4, 2)))
    expected = pose_covariance(measurement_covariance(Calibration(-800.0, 600.0, 0.1, 0.002), 0.04, 'top_edge',
                                                      noise.sigma))
    assert list(odom.pose.covariance) == pytest.approx(list(expected), rel=1e-12)
    assert odom.pose.covariance[0] == odom.pose.covariance[7] > 0 and odom.pose.covariance[35] > 0

    # The tracker: unknown encoding, a float image, a truncated buffer; then a good mono8 image.
    recorder.clear()
    grey = np.full((120, 160), 255, np.uint8)
    grey[20:100, 40:120] = aruco.marker_image(aruco.get_dictionary('DICT_4X4_50'), 23, 80)
    # One at a time, each said before the next goes (rospy keeps only the newest of a burst); the float
    # image's line is held back: its kind (encoding) was said less than 10 s before.
    for bad, said in ((image_message(ros, 'no_such_encoding', grey), "skipped a 'no_such_encoding' image"),
                      (image_message(ros, '32FC1', np.zeros((120, 160), np.float32)), None),
                      (image_message(ros, 'bgr8', np.zeros((120, 160, 3), np.uint8), data=b'\0' * 100),
                       'data must hold step × height = 57600 bytes')):
        images.publish(bad)
        if said:
            wait_for_log(process.log_path, said, 20)
    publish_until(images, lambda: image_message(ros, 'mono8', grey),
                  lambda: recorder.get('/camera_0/tracker/positions_stamped') and
                  recorder.get('/camera_0/tracker/marker_corners'), 20, 'the tracker output')
    recorded = recorder.stop()
    positions.unregister()
    images.unregister()
    frame = recorded['/camera_0/tracker/positions_stamped'][-1]
    assert list(frame.data[2:3]) == [23] and len(frame.data) == 11
    # The marker's outer edges lie between pixels 39 | 40, 119 | 120 (x) and 19 | 20, 99 | 100 (y).
    fine, size = frame_of_message(recorded['/camera_0/tracker/marker_corners'][-1])
    assert size == (160, 120)
    assert fine.ids.tolist() == [23]
    assert fine.corners[0].ravel() == pytest.approx([39.5, 19.5, 119.5, 19.5, 119.5, 99.5, 39.5, 99.5], abs=0.05)
    assert process.poll() is None
    log = open(process.log_path).read()
    assert "skipped a 'no_such_encoding' image" in log and 'Publish bgr8, rgb8, mono8 or bayer_*' in log
    assert 'positions_stamped has 1 entries' in log and 'tag ID 60 is outside the dictionary' in log
    assert "positions_stamped with a layout (['pixels'])" in log
    assert ('now taking /camera_0/tracker/positions_stamped from %s (nothing usable from /stray' % ros.get_name()) in log


def test_missing_calibration_is_one_fatal_line_naming_file_and_command(ros, launch, tmp_path):
    process = launch.start(None, os.path.join(HERE, 'launch', 'one_camera.launch'), calibration_dir=str(tmp_path))
    expected = str(tmp_path / 'camera_0_transformer.yaml')
    wait_for(lambda: any('transformer-2] process has ' + end in line for line in log_lines(process.log_path)
                         for end in ('died', 'finished')), 30, 'the transformer to exit')
    log = open(process.log_path).read()
    fatal = [line for line in log.splitlines() if '[FATAL]' in line]
    assert len(fatal) == 1, log
    assert expected in fatal[0] and 'transformer_calibration.launch' in fatal[0]
    assert 'exit code 1' in log
    assert process.poll() is None   # the rest of the launch (the tracker) keeps running
