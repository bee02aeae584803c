"""The recorder: an experiment recorded on ARGoS's signal with the simulated arena and the fused
pipeline; bags always closed, whatever ends the recorder; the disk threshold."""
import glob
import os
import shutil
import signal
import subprocess
import time

import numpy as np
import pytest

from conftest import ORIGIN_ARG
from ros_helpers import node_pid, wait_for_subscribers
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
    launch.start('tycho_launchers', 'multi_camera.launch', camera='sim', fusion='builtin', robot_count=ROBOTS,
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
        clock.sleep(8.0, timeout=60)
        counted = counter.snapshot()
        stop_time = clock.now()
        status.publish(String('Stopped'))
        stopped = wait_state(states, 'idle', 60)
    finally:
        clock.stop()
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


def recorder_alone(launch, tmp_path, **args):
    return launch.start('tycho_launchers', 'recorder.launch', output_dir=str(tmp_path), compress='false', **args)


def call(ros, service):
    from std_srvs.srv import Trigger
    ros.wait_for_service(service, 30)
    return ros.ServiceProxy(service, Trigger)()


def record_processes():
    out = subprocess.run(['pgrep', '-f', '__name:=recorder_(summary|video)_record'], stdout=subprocess.PIPE)
    return [int(p) for p in out.stdout.split()]


@pytest.mark.parametrize('ending', ['SIGINT', 'SIGTERM', 'SIGKILL', 'roslaunch'])
def test_bags_are_closed_however_the_recorder_ends(ros, launch, tmp_path, ending):
    import rosbag
    from sensor_msgs.msg import Image
    from std_msgs.msg import UInt32MultiArray
    positions = ros.Publisher('/camera_0/tracker/positions_stamped', UInt32MultiArray, queue_size=10)
    images = ros.Publisher('/camera_2/camera/image_rect_color', Image, queue_size=10)
    states = state_recorder(ros)
    recorder_alone(launch, tmp_path, min_free_gb=0)
    wait_state(states, 'idle', 30)
    assert call(ros, '/recorder/start').success
    recording = wait_state(states, 'recording', 30)
    frame = Image(height=480, width=640, encoding='mono8', step=640, data=bytes(640 * 480))
    for k in range(40):
        now = ros.Time.now()
        positions.publish(UInt32MultiArray(data=[now.secs, now.nsecs]))
        frame.header.stamp = now
        images.publish(frame)
        time.sleep(0.025)
    assert len(record_processes()) == 2
    if ending == 'roslaunch':
        launch.stop_all()
    else:
        os.kill(node_pid(ros, '/recorder'), getattr(signal, ending))
    deadline = time.time() + 30
    while record_processes() and time.time() < deadline:
        time.sleep(0.2)
    assert record_processes() == [], 'a record process outlived the recorder'
    assert not glob.glob(str(tmp_path / '*.active'))
    for path in recording.bags:
        with rosbag.Bag(path) as bag:
            assert bag.get_message_count() > 10, path


def test_the_disk_threshold_refuses_a_recording_and_stops_one(ros, launch, tmp_path):
    import rosbag
    from sensor_msgs.msg import Image
    free_gb = shutil.disk_usage(str(tmp_path)).free / 1e9
    states = state_recorder(ros)
    recorder_alone(launch, tmp_path, min_free_gb=free_gb + 1.0)
    wait_state(states, 'idle', 30)
    answer = call(ros, '/recorder/start')
    assert not answer.success and str(tmp_path) in answer.message and 'GB free' in answer.message
    assert wait_state(states, 'error', 10).reason == answer.message
    assert not os.listdir(str(tmp_path))
    launch.stop_all()

    # A threshold 40 MB below the free space: crossed once the video bag holds about 40 MB.
    images = ros.Publisher('/camera_2/camera/image_rect_color', Image, queue_size=10)
    free_gb = shutil.disk_usage(str(tmp_path)).free / 1e9
    states.clear()
    recorder_alone(launch, tmp_path, min_free_gb=free_gb - 0.04)
    wait_state(states, 'idle', 30)
    assert call(ros, '/recorder/start').success
    frame = Image(height=1220, width=1620, encoding='bgr8', step=1620 * 3,
                  data=np.random.default_rng(0).integers(0, 256, 1620 * 1220 * 3, dtype=np.uint8).tobytes())
    deadline = time.time() + 60
    while states.get('/recorder/state')[-1].state == 'recording' and time.time() < deadline:
        frame.header.stamp = ros.Time.now()
        images.publish(frame)
        time.sleep(0.05)
    stopped = wait_state(states, 'error', 30)
    assert 'GB free, below min_free_gb' in stopped.reason and 'closed' in stopped.reason
    assert not glob.glob(str(tmp_path / '*.active'))
    with rosbag.Bag(stopped.bags[1]) as bag:
        assert bag.get_message_count('/camera_2/camera/image_rect_color') > 0
