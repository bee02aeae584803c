"""The recorder: an experiment recorded on ARGoS's signal with the simulated arena and the fused
pipeline; bags always closed, whatever ends the recorder; the disk threshold."""
import csv
import glob
import os
import subprocess
import time

import numpy as np
import pytest
import yaml

from conftest import ORIGIN_ARG
from ros_helpers import forget_dead_nodes, wait_for, wait_for_log, wait_for_subscribers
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
    from tycho_msgs.msg import MarkerCorners
    summary = {'/camera_%d/camera/image_rect_color/compressed' % i: CompressedImage for i in range(3)}
    summary.update({'/camera_%d/camera/camera_info' % i: CameraInfo for i in range(3)})
    summary.update({'/camera_%d/tracker/positions_stamped' % i: UInt32MultiArray for i in range(3)})
    summary.update({'/camera_%d/tracker/marker_corners' % i: MarkerCorners for i in range(3)})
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
        if path == summary_bag:
            # Everything the test had received when it asked for the stop: the recorder's ~stop_delay lets
            # the messages still on their way to it arrive.
            assert not lost, 'lost while recording: %s' % lost
        else:
            # Raw images (1.5 MB each, 22 MB/s) on a machine whose disk is slow: the image publisher's
            # queue drops one now and then (a clean-clone CI lost 2 of 413 early in the recording).
            assert found >= 0.99 * expected
    import cv2
    import rosbag
    with rosbag.Bag(summary_bag) as bag:
        _, compressed, _ = next(bag.read_messages(topics=['/camera_1/camera/image_rect_color/compressed']))
        # The calibration each transformer used (latched, sent before the recording began).
        calibrations = {topic: msg for topic, msg, _ in bag.read_messages(topics=['/camera_%d/calibration' % i
                                                                                 for i in range(3)])}
    assert compressed.format == 'bgr8; jpeg compressed bgr8'
    assert cv2.imdecode(np.frombuffer(compressed.data, np.uint8), cv2.IMREAD_COLOR).shape == (610, 810, 3)
    for i in range(3):
        msg = calibrations['/camera_%d/calibration' % i]
        path = os.path.join(calibration_dir, 'camera_%d_transformer.yaml' % i)
        assert msg.path == path and yaml.safe_load(msg.yaml) == yaml.safe_load(open(path))

    # The recorded experiment exported: one row per fused pose recorded, each robot in the summary.
    export = subprocess.run(['rosrun', 'tycho_recorder', 'export', summary_bag, '--quiet'], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, universal_newlines=True, timeout=120)
    assert export.returncode == 0, export.stdout
    stem = summary_bag[:-len('.bag')]
    with open(stem + '-poses.csv') as stream:
        rows = list(csv.DictReader(stream))
    fused = bag_stamps(summary_bag)
    assert len(rows) == sum(len(fused['/epuck_%d/odometry/filtered' % j]) for j in range(ROBOTS))
    backed = [r for r in rows if r['stale'] == 'False']
    assert len(backed) >= 0.95 * len(rows) and sum(1 for r in rows if r['cameras']) >= 0.95 * len(rows)
    with open(stem + '-robots.csv') as stream:
        assert sorted(int(r['robot']) for r in csv.DictReader(stream)) == list(range(ROBOTS))
    assert os.path.getsize(stem + '-trajectories.png') > 10000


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
    assert forget_dead_nodes(ros) == ['/killed_record']     # what the kill left at the master
    assert os.path.exists(path + '.active') and not os.path.exists(path)
    assert finish_bag(path, reindex_bag) == (True, 'was left active: reindexed')
    with rosbag.Bag(path) as bag:
        assert bag.get_message_count('/camera_2/camera/image_rect_color') >= 40
    assert sorted(os.listdir(str(tmp_path))) == ['killed.bag', 'killed.bag.log']


class DataSource(object):
    """What there is to record: a String on /tycho_test/data 20 times a second, until stop()."""

    def __init__(self, ros):
        import threading
        from std_msgs.msg import String
        self.publisher = ros.Publisher('/tycho_test/data', String, queue_size=10)
        self.stopped = threading.Event()
        self.thread = threading.Thread(target=self._run, args=(String,), daemon=True)
        self.thread.start()

    def _run(self, String):
        while not self.stopped.wait(0.05):                # 20 a second, on wall time
            self.publisher.publish(String('data'))

    def stop(self):
        self.stopped.set()
        self.thread.join()


@pytest.fixture
def recorder_alone(ros, launch, tmp_path):
    """recorder.launch recording one topic of the test's (no cameras, no compressors): (process,
    state recorder, /argos3/status publisher)."""
    from std_msgs.msg import String
    states = state_recorder(ros)
    source = DataSource(ros)
    process = launch.start('tycho_launchers', 'recorder.launch', output_dir=str(tmp_path), video='false',
                           min_free_gb=0, summary_topics="['/tycho_test/data']")
    status = ros.Publisher('/argos3/status', String, queue_size=1000)
    try:
        wait_for_subscribers(status)
        wait_state(states, 'idle', 60)
        yield process, states, status
    finally:
        source.stop()


def recordings(states):
    """The distinct summary bags the recorder reported recording, in order."""
    bags = []
    for msg in states.get('/recorder/state'):
        if msg.state == 'recording' and msg.bags and msg.bags[0] not in bags:
            bags.append(msg.bags[0])
    return bags


def test_a_quick_restart_is_recorded_and_a_killed_recorder_comes_back(ros, recorder_alone, tmp_path):
    from std_msgs.msg import String
    from ros_helpers import node_pid
    process, states, status = recorder_alone
    status.publish(String('Started'))
    wait_state(states, 'recording', 60)
    # The experiment restarted at once: Stopped, then Started 0.2 s later.
    status.publish(String('Stopped'))
    time.sleep(0.2)                                       # ARGoS's pace, on wall time
    status.publish(String('Started'))
    wait_for(lambda: len(recordings(states)) == 2, 60, 'a second recording')
    assert states.get('/recorder/state')[-1].state == 'recording'
    status.publish(String('Stopped'))
    wait_state(states, 'idle', 60)
    first, second = recordings(states)
    assert first != second and os.path.exists(first) and os.path.exists(second)

    # kill -9: roslaunch starts the recorder again, and the next Started is recorded.
    pid = node_pid(ros, '/recorder')
    os.kill(pid, 9)
    wait_for(lambda: _pid_or_none(ros, '/recorder') not in (None, pid), 60, 'the recorder respawned')
    wait_for_subscribers(status)
    wait_state(states, 'idle', 60)
    status.publish(String('Started'))
    wait_for(lambda: len(recordings(states)) == 3, 60, 'a recording after the respawn')
    status.publish(String('Stopped'))
    wait_state(states, 'idle', 60)
    assert not glob.glob(str(tmp_path / '*.active'))


def _pid_or_none(ros, name):
    from ros_helpers import node_pid
    try:
        return node_pid(ros, name)
    except Exception:                                     # not registered (yet), or gone
        return None


def test_a_status_flood_collapses_and_the_services_answer(ros, recorder_alone):
    import rospy
    from std_msgs.msg import String
    from std_srvs.srv import Trigger
    process, states, status = recorder_alone
    start_line = len(open(process.log_path).read().splitlines())
    stop_service = rospy.ServiceProxy('/recorder/stop', Trigger)
    stop_service.wait_for_service(30)
    latencies, stop_flood = [], []

    def flood():
        k, begin = 0, time.time()
        while not stop_flood:
            status.publish(String(('Started', 'Stopped', 'Bogus')[k % 3]))
            k += 1
            ahead = begin + k / 1000.0 - time.time()
            if ahead > 0:
                time.sleep(ahead)                         # 1 000 messages a second, on wall time
    import threading
    thread = threading.Thread(target=flood, daemon=True)
    thread.start()
    flood_start = time.time()
    try:
        for _ in range(10):
            asked = time.time()
            stop_service()
            latencies.append(time.time() - asked)
            time.sleep(0.5)                               # a user's pace, on wall time
    finally:
        stop_flood.append(True)
        thread.join()
    flood_end = time.time()
    status.publish(String('Stopped'))                     # the flood's last meaning: stopped
    wait_state(states, 'idle', 60)
    settled = time.time() - flood_end
    made = recordings(states)
    # Idle it stays: a later request is the next thing that happens.
    status.publish(String('Started'))
    wait_for(lambda: len(recordings(states)) == len(made) + 1, 60, 'the recording after the flood')
    status.publish(String('Stopped'))
    wait_state(states, 'idle', 60)
    lines = open(process.log_path).read().splitlines()[start_line:]
    recorder_lines = [line for line in lines if '[recorder-' not in line and ('WARN' in line or 'INFO' in line)]
    print('flood of 1 000 status messages a second for %.1f s: ~stop answered in at most %.0f ms, %d recordings, '
          'idle %.1f s after the flood, %d log lines' % (flood_end - flood_start, max(latencies) * 1e3, len(made),
                                                         settled, len(recorder_lines)))
    assert max(latencies) < 1.0 and settled < 10.0
    assert len(recorder_lines) <= 3 * 21 + 10
