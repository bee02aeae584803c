"""The recorder: an experiment recorded on ARGoS's signal with the simulated arena and the fused
pipeline; bags always closed, whatever ends the recorder; the disk threshold."""
import glob
import os
import time

import numpy as np
import pytest

from conftest import ORIGIN_ARG
from ros_helpers import wait_for, wait_for_log, wait_for_subscribers
from tycho_common.probe import SimClock, TopicRecorder

pytestmark = pytest.mark.integration
ROBOTS = 6


def state_recorder(ros):
    from tycho_msgs.msg import RecorderState
    return TopicRecorder(ros, {'/recorder/state': RecorderState})


def wait_state(states, state, timeout):
    states.wait_until(lambda m: m['/recorder/state'] and m['/recorder/state'][-1].state == state, timeout,
                      'recorder state %s' % state)
    return states.get('/recorder/state')[-1]


def bag_stamps(path):
    """{topic: set of header stamps (s, rounded to the µs)} of a bag, opened with the rosbag API."""
    import rosbag
    out = {}
    with rosbag.Bag(path) as bag:
        for topic, msg, _ in bag.read_messages():
            out.setdefault(topic, set()).add(round(msg_stamp(msg), 6))
    return out


def msg_stamp(msg):
    if hasattr(msg, 'header'):
        return msg.header.stamp.to_sec()
    return msg.data[0] + msg.data[1] * 1e-9      # positions_stamped: the stamp is in the data


def test_an_experiment_is_recorded_on_argos_signal(ros, launch, calibration_dir, tmp_path):
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import CameraInfo, CompressedImage, Image
    from std_msgs.msg import String, UInt32MultiArray
    summary = {'/camera_%d/camera/image_rect_color/compressed' % i: CompressedImage for i in range(3)}
    summary.update({'/camera_%d/camera/camera_info' % i: CameraInfo for i in range(3)})
    summary.update({'/camera_%d/tracker/positions_stamped' % i: UInt32MultiArray for i in range(3)})
    summary.update({'/epuck_%d/odometry/filtered' % j: Odometry for j in range(ROBOTS)})
    summary.update({'/camera_%d/epuck_%d/odom' % (i, j): Odometry for i in range(3) for j in range(ROBOTS)})
    video = {'/camera_2/camera/image_rect_color': Image}
    video.update({'/camera_%d/camera/camera_info' % i: CameraInfo for i in range(3)})
    counter = TopicRecorder(ros, dict(summary, **video), keep=lambda m: round(msg_stamp(m), 6))
    states = state_recorder(ros)
    clock = SimClock(ros)
    status = ros.Publisher('/argos3/status', String, queue_size=10)
    process = launch.start('tycho_launchers', 'multi_camera.launch', camera='sim', fusion='builtin', robot_count=ROBOTS,
                 last_tag=ROBOTS - 1, calibration_dir=calibration_dir, arena_origin=ORIGIN_ARG, use_sim_time='true',
                 real_time_factor=0.5, record='true', record_dir=str(tmp_path), min_free_gb=0)
    try:
        # Every topic but the per-tag odometry of cameras 0 and 1 (a robot may stay out of their view).
        counter.wait_until(lambda m: all(v for t, v in m.items() if not t.startswith(('/camera_0/epuck', '/camera_1/epuck'))),
                           120, 'every topic to record')
        counter.wait_connected(30)
        wait_for_subscribers(status)
        wait_state(states, 'idle', 30)
        status.publish(String('Initialized'))
        status.publish(String('Started'))
        started = wait_state(states, 'recording', 60)
        counter.clear()
        status.publish(String('Started'))          # while recording: nothing changes, and it says so
        status.publish(String('Bogus'))
        clock.sleep(8.0, timeout=60)
        counted = counter.snapshot()
        stop_time = clock.now()
        status.publish(String('Stopped'))
        stopped = wait_state(states, 'idle', 60)
        status.publish(String('Stopped'))          # while idle: nothing changes, and it says so
        wait_for_log(process.log_path, 'nothing is recording; nothing changed', 30)
    finally:
        clock.stop()
    assert [m.state for m in states.get('/recorder/state')][-3:] == ['recording', 'stopping', 'idle']
    log = open(process.log_path).read()
    assert 'ARGoS initialised its experiment' in log and 'start asked while recording' in log
    assert "unknown /argos3/status 'Bogus'" in log and 'nothing is recording; nothing changed' in log
    assert list(stopped.bags) == list(started.bags) and len(started.bags) == 2
    summary_bag, video_bag = started.bags
    assert summary_bag.endswith('-summary.bag') and video_bag == summary_bag.replace('-summary.bag', '-video.bag')
    assert os.path.dirname(summary_bag) == str(tmp_path) and not glob.glob(str(tmp_path / '*.active'))
    print('recorder: %s' % stopped.reason)
    for path, topics in ((summary_bag, summary), (video_bag, video)):
        topics = [t for t in topics if counted[t]]       # what was published while recording
        recorded = bag_stamps(path)
        missing = sorted(set(topics) - set(recorded))
        assert not missing, '%s lacks %s' % (os.path.basename(path), missing)
        expected = sum(len(set(counted[t])) for t in topics)
        found = sum(len(set(counted[t]) & recorded[t]) for t in topics)
        lost = {t: sorted(set(counted[t]) - recorded[t]) for t in topics if set(counted[t]) - recorded[t]}
        if lost:
            print('  not in the bag: %s (recording stopped at %.3f)' % (lost, stop_time))
        print('%s: %d of %d messages published while recording (%.2f %%), %.1f MB'
              % (os.path.basename(path), found, expected, 100.0 * found / expected, os.path.getsize(path) / 1e6))
        assert found >= 0.999 * expected
    import cv2
    import rosbag
    with rosbag.Bag(summary_bag) as bag:
        _, compressed, _ = next(bag.read_messages(topics=['/camera_1/camera/image_rect_color/compressed']))
    assert compressed.format == 'bgr8; jpeg compressed bgr8'
    assert cv2.imdecode(np.frombuffer(compressed.data, np.uint8), cv2.IMREAD_COLOR).shape == (610, 810, 3)


def test_a_bag_left_active_is_reindexed(ros, tmp_path):
    import rosbag
    import roslib.packages
    from sensor_msgs.msg import Image
    from tycho_recorder.recording import finish_bag, record_command, reindex_bag, start_recorder
    publisher = ros.Publisher('/camera_2/camera/image_rect_color', Image, queue_size=10)
    path = str(tmp_path / 'killed.bag')
    binary = roslib.packages.find_node('rosbag', 'record')[0]
    recorder = start_recorder(record_command(binary, path, ['/camera_2/camera/image_rect_color'], 'killed_record',
                                             16), path + '.log')
    wait_for_subscribers(publisher)
    frame = Image(height=240, width=320, encoding='bgr8', step=960, data=bytes(320 * 240 * 3))
    for k in range(60):                            # 14 MB: chunks of 768 KB written to the file
        frame.header.stamp = ros.Time.now()
        publisher.publish(frame)
        time.sleep(0.02)                           # 50 frames a second, on wall time
    # Killed once 40 frames' worth of chunks are in the file.
    wait_for(lambda: os.path.getsize(path + '.active') >= 40 * 320 * 240 * 3, 30, 'the recorder to write')
    recorder.kill()                                # no chance to close the bag
    recorder.wait()
    assert os.path.exists(path + '.active') and not os.path.exists(path)
    assert finish_bag(path, reindex_bag) == (True, 'was left active: reindexed')
    with rosbag.Bag(path) as bag:
        assert bag.get_message_count('/camera_2/camera/image_rect_color') >= 40
    assert sorted(os.listdir(str(tmp_path))) == ['killed.bag', 'killed.bag.log']
