"""The tracker's images as rospy receives them (tycho_common.image_message.ImageView): every image of a
rospy and of a C++ publisher (image_transport's republish) tracked, the connection visible to ROS's
tools; one publisher at a time (a second one refused while the first is registered and sends; one that
is connected but silent, or never answers, locks nobody out); malformed messages skipped with a line
and tracking going on."""
import os
import signal
import subprocess
import threading

import numpy as np
import pytest

from hostile import ScriptedPublisher, serialised, SilentPublisher
from ros_helpers import (EXAMPLE_CALIBRATION, forget_dead_nodes, image_message, log_lines, publish_until, wait_for,
                         wait_for_log, wait_for_subscribers)
from tycho_common import aruco
from tycho_common.checks import IDLE_SWITCH
from tycho_common.master import outbound_subscribers
from tycho_common.probe import TopicRecorder

pytestmark = pytest.mark.integration
HERE = os.path.dirname(os.path.abspath(__file__))
IMAGES = '/camera_0/camera/image_rect'
POSITIONS = '/camera_0/tracker/positions_stamped'


def tag_image(ros, tag):
    """A mono8 image of one marker, stamped now."""
    grey = np.full((120, 160), 255, np.uint8)
    grey[20:100, 40:120] = aruco.marker_image(aruco.get_dictionary('DICT_4X4_50'), tag, 80)
    return image_message(ros, 'mono8', grey)


def tags_of(msg):
    return msg.data[2::9]


def start_tracker(ros, launch, tmp_path):
    from std_msgs.msg import UInt32MultiArray
    (tmp_path / 'camera_0_transformer.yaml').write_text(EXAMPLE_CALIBRATION)
    process = launch.start(None, os.path.join(HERE, 'launch', 'one_camera.launch'), calibration_dir=str(tmp_path))
    recorder = TopicRecorder(ros, {POSITIONS: UInt32MultiArray})
    recorder.wait_connected(60)
    return process, recorder


def wait_for_connection(publisher, topic, subscriber, timeout):
    """Until `publisher`'s bus information lists its connection to `subscriber` on `topic`."""
    import rosgraph
    wait_for(lambda: (topic, subscriber) in outbound_subscribers(rosgraph.get_master_uri(), '/tycho_tests', publisher),
             timeout, '%s to connect to %s on %s' % (subscriber, publisher, topic))


def send_paced(ros, publisher, tag, count):
    """Publishes `count` images of `tag` at a camera's rate; their stamps."""
    sent = []
    for _ in range(count):
        msg = tag_image(ros, tag)
        sent.append((msg.header.stamp.secs, msg.header.stamp.nsecs))
        publisher.publish(msg)
        ros.rostime.wallsleep(0.1)                 # paces the images at a camera's rate (wall time)
    return sent


def test_every_image_of_a_rospy_and_a_cpp_publisher_is_tracked(ros, launch, tmp_path, roscore):
    from sensor_msgs.msg import Image
    process, recorder = start_tracker(ros, launch, tmp_path)
    images = ros.Publisher(IMAGES, Image, queue_size=50)
    wait_for_subscribers(images, 60)
    sent = send_paced(ros, images, 23, 30)
    recorder.wait_until(lambda m: len(m[POSITIONS]) >= 30, 30, 'positions of 30 images')
    got = recorder.get(POSITIONS)
    assert [tuple(p.data[:2]) for p in got] == sent and all(list(tags_of(p)) == [23] for p in got)
    info = subprocess.check_output(['rosnode', 'info', '/camera_0/tracker'], env=roscore, universal_newlines=True)
    assert IMAGES in info and ros.get_name() in info     # the connection is listed, with its peer
    images.unregister()

    # A C++ publisher: image_transport's republish relays the test's images to the tracker.
    relay = subprocess.Popen(['rosrun', 'image_transport', 'republish', 'raw', 'in:=/relay_in', 'raw',
                              'out:=' + IMAGES, '__name:=relay'], env=roscore, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
    try:
        source = ros.Publisher('/relay_in', Image, queue_size=50)
        wait_for_subscribers(source, 60)
        wait_for_connection('/relay', IMAGES, '/camera_0/tracker', 60)
        # The relay takes the topic once the test's own publisher is no longer registered (or silent).
        publish_until(source, lambda: tag_image(ros, 7),
                      lambda: any(list(tags_of(p)) == [7] for p in recorder.get(POSITIONS)), 30, 'the relay\'s images')
        recorder.clear()
        stamps = send_paced(ros, source, 7, 30)
        recorder.wait_until(lambda m: len(m[POSITIONS]) >= 30, 30, 'positions of 30 relayed images')
        got = recorder.get(POSITIONS)
        assert [tuple(p.data[:2]) for p in got] == stamps and all(list(tags_of(p)) == [7] for p in got)
        source.unregister()
    finally:
        relay.send_signal(signal.SIGINT)                  # a node's clean end: it unregisters
        relay.wait()
    recorder.stop()
    assert process.poll() is None


class Camera(object):
    """Publishes images of `tag` at a camera's rate from a thread, until stopped; `sent` their stamps."""

    def __init__(self, ros, publisher, tag):
        self.sent, self._stop = set(), threading.Event()
        self.thread = threading.Thread(target=self._run, args=(ros, publisher, tag), daemon=True)
        self.thread.start()

    def _run(self, ros, publisher, tag):
        while not self._stop.is_set():
            msg = tag_image(ros, tag)
            self.sent.add((msg.header.stamp.secs, msg.header.stamp.nsecs))   # before the tracker can answer
            publisher.publish(msg)
            ros.rostime.wallsleep(0.1)                 # paces the images at a camera's rate (wall time)

    def stop(self):
        self._stop.set()
        self.thread.join()


def test_one_publisher_at_a_time_and_nobody_locked_out(ros, launch, tmp_path, roscore):
    import rosgraph
    from sensor_msgs.msg import Image
    process, recorder = start_tracker(ros, launch, tmp_path)
    silent = SilentPublisher(rosgraph.get_master_uri(), [IMAGES], Image._type)    # never answers XML-RPC
    # One image stamped when the tracker connects, then silence on an open connection.
    idle = ScriptedPublisher(rosgraph.get_master_uri(), IMAGES, Image._type, Image._md5sum,
                             lambda: [serialised(tag_image(ros, 5))], caller_id='/idle_camera')
    other = camera = None
    try:
        # The idle publisher's one image makes it the source; silent ever since, it locks nobody out.
        recorder.wait_until(lambda m: any(list(tags_of(p)) == [5] for p in m[POSITIONS]), 60,
                            'the idle publisher\'s image')
        images = ros.Publisher(IMAGES, Image, queue_size=5)
        wait_for_subscribers(images, 60)
        camera = Camera(ros, images, 23)
        recorder.wait_until(lambda m: any(tuple(p.data[:2]) in camera.sent for p in m[POSITIONS]), 30,
                            'the camera\'s images tracked')
        wait_for_log(process.log_path, 'now taking %s from %s' % (IMAGES, ros.get_name()), 10)

        # A second publisher that sends all the time is refused while this one is registered and sends.
        other = subprocess.Popen(['rostopic', 'pub', '-s', '-r', '20', '__name:=second_camera', IMAGES, 'sensor_msgs/Image',
                                  '{header: {stamp: now}, height: 1, width: 1, encoding: mono8, step: 1, data: [9]}'],
                                 env=roscore, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        wait_for_log(process.log_path, 'refused a message from /second_camera', 60)
        recorder.clear()
        recorder.wait_until(lambda m: len(m[POSITIONS]) >= 30, 30, 'positions of 30 images')
        got = recorder.get(POSITIONS)
        assert all(tuple(p.data[:2]) in camera.sent for p in got) and all(list(tags_of(p)) == [23] for p in got)

        # Once this publisher is gone, the second one's images are tracked.
        camera.stop()
        images.unregister()
        recorder.clear()
        recorder.wait_until(lambda m: len(m[POSITIONS]) >= 5, 10 + 3 * IDLE_SWITCH, 'the second publisher\'s images')
        assert all(list(tags_of(p)) == [] for p in recorder.get(POSITIONS)[1:])
        wait_for_log(process.log_path, 'now taking %s from /second_camera' % IMAGES, 10)
    finally:
        if camera is not None:
            camera.stop()
        silent.close()
        idle.close()
        if other is not None:
            other.send_signal(signal.SIGINT)
            other.wait()
    recorder.stop()
    assert process.poll() is None
    assert not [line for line in log_lines(process.log_path) if 'Traceback' in line or 'unexpected error' in line]


def test_malformed_images_are_skipped_and_tracking_goes_on(ros, launch, tmp_path):
    import rosgraph
    from sensor_msgs.msg import Image
    process, recorder = start_tracker(ros, launch, tmp_path)

    def messages():   # stamped when the tracker connects
        good = serialised(tag_image(ros, 3))
        return [good, good[:10], good[:-5], bytes(len(good)), serialised(tag_image(ros, 4))]
    publisher = ScriptedPublisher(rosgraph.get_master_uri(), IMAGES, Image._type, Image._md5sum, messages,
                                  interval=0.2)
    try:
        recorder.wait_until(lambda m: len(m[POSITIONS]) >= 2, 60, 'positions of the two good images')
        got = recorder.get(POSITIONS)
        assert [list(tags_of(p)) for p in got] == [[3], [4]]
        wait_for_log(process.log_path, 'skipped a malformed image', 10)
    finally:
        publisher.close()
    recorder.stop()
    assert process.poll() is None


def misbehaving_publishers(ros):
    """What a publisher that took over a camera's topic once sent (name, messages, interval s): none of
    it a usable image, all of it on a connection that stays open."""
    from sensor_msgs.msg import Image
    good = serialised(tag_image(ros, 7))
    wrong_size = Image(height=1220, width=1620, encoding='mono8', step=1620, data=bytes(1000))
    wrong_size.header.stamp = ros.Time.now()
    huge = Image(height=8000, width=8200, encoding='mono8', step=8200)
    huge.header.stamp = ros.Time.now()
    huge.data = bytes(8200 * 8000)                                            # 65.6 MB
    huge_bytes = serialised(huge)
    return [
        ('a length field that lies', lambda: [(10 * 1000 * 1000, good)], 0.0),
        ('a message one byte a second', lambda: [(len(good), good[:1])] + [bytearray(good[k:k + 1])
                                                                            for k in range(1, 30)], 1.0),
        ('garbage', lambda: [bytes(np.random.default_rng(k).integers(0, 256, 5000, np.uint8)) for k in range(40)], 0.1),
        ('width × height not the data', lambda: [serialised(wrong_size)] * 40, 0.1),
        ('65 MB images', lambda: [huge_bytes] * 10, 0.3),
    ]


def test_a_misbehaving_publisher_never_keeps_the_camera_out(ros, launch, tmp_path):
    """The camera's connection drops, a publisher that sends nothing usable is the topic's only one; the
    camera comes back: its images are tracked again within IDLE_SWITCH (and a little), whatever the
    other sends, and the tracker's memory stays bounded."""
    import rosgraph
    from sensor_msgs.msg import Image
    from ros_helpers import memory_mb, node_pid
    process, recorder = start_tracker(ros, launch, tmp_path)
    pid = node_pid(ros, '/camera_0/tracker')
    steady = None
    taken = {}
    for name, messages, interval in misbehaving_publishers(ros):
        intruder = ScriptedPublisher(rosgraph.get_master_uri(), IMAGES, Image._type, Image._md5sum, messages,
                                     caller_id='/intruder', interval=interval)
        wait_for(lambda: intruder.sent >= 1, 60, '%s to be sent' % name)      # the topic's only publisher
        images = ros.Publisher(IMAGES, Image, queue_size=5)
        camera = Camera(ros, images, 23)
        try:
            back = ros.get_time()
            recorder.wait_until(lambda m: any(tuple(p.data[:2]) in camera.sent for p in m[POSITIONS]),
                                IDLE_SWITCH + 20, 'the camera back beside %s' % name)
            taken[name] = ros.get_time() - back
        finally:
            camera.stop()
            images.unregister()                    # the camera's connection drops again
            intruder.close()
        steady = memory_mb(pid) if steady is None else steady
        recorder.clear()
    # The camera goes on alone.
    images = ros.Publisher(IMAGES, Image, queue_size=5)
    camera = Camera(ros, images, 23)
    try:
        recorder.wait_until(lambda m: len(m[POSITIONS]) >= 20, 30, 'the camera alone')
    finally:
        camera.stop()
    final = memory_mb(pid)
    print('camera tracked again after: %s; tracker RSS %.0f MB after the first, %.0f MB at the end, peak %.0f MB'
          % (', '.join('%s %.1f s' % item for item in taken.items()), steady, final, memory_mb(pid, 'VmHWM')))
    assert all(seconds < IDLE_SWITCH + 3.0 for seconds in taken.values()), taken
    # Back to its steady size (it grew by 230 MB, for good, before).
    assert final < steady + 10
    assert process.poll() is None
    assert not [line for line in log_lines(process.log_path) if 'Traceback' in line or 'unexpected error' in line]


def test_a_killed_publisher_is_left_quietly_and_shutdown_leaves_no_subscriber(ros, launch, tmp_path, roscore):
    import rosgraph
    from sensor_msgs.msg import Image
    from tycho_common.master import topic_publishers
    process, recorder = start_tracker(ros, launch, tmp_path)
    # The camera driver in a process of its own, killed: the master still lists it as a publisher.
    driver = subprocess.Popen(['rostopic', 'pub', '-r', '10', '__name:=doomed_camera', IMAGES, 'sensor_msgs/Image',
                               '{header: {stamp: now}, height: 1, width: 1, encoding: mono8, step: 1, data: [9]}'],
                              env=roscore, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    recorder.wait_until(lambda m: len(m[POSITIONS]) >= 3, 60, 'the driver\'s images')
    driver.kill()
    driver.wait()
    assert '/doomed_camera' in topic_publishers(rosgraph.get_master_uri(), '/tycho_tests')[IMAGES]
    start = len(log_lines(process.log_path))
    images = ros.Publisher(IMAGES, Image, queue_size=5)
    camera = Camera(ros, images, 23)
    try:
        recorder.wait_until(lambda m: any(tuple(p.data[:2]) in camera.sent for p in m[POSITIONS]), IDLE_SWITCH + 10,
                            'the new camera\'s images')
        # 15 s of the new camera's frames (the tracker retried the dead one every 10 s before).
        recorder.clear()
        recorder.wait_until(lambda m: len(m[POSITIONS]) >= 150, 60, '150 frames of the new camera')
    finally:
        camera.stop()
    # At most: the new camera refused while the dead one might still send (IDLE_SWITCH), then taken.
    about_the_dead = [line for line in log_lines(process.log_path, start) if 'doomed_camera' in line]
    assert len(about_the_dead) <= 2 and 'now taking' in about_the_dead[-1], about_the_dead
    assert not [line for line in log_lines(process.log_path, start) if 'refused' in line.lower() and 'connect' in line.lower()]
    launch.stop_all()
    subscribers = dict(rosgraph.Master('/tycho_tests').getSystemState()[1])
    assert '/camera_0/tracker' not in subscribers.get(IMAGES, []), 'a subscriber left at the master after shutdown'
    assert forget_dead_nodes(ros) == ['/doomed_camera']      # what the kill left, as `rosnode cleanup` sees it
