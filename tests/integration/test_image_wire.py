"""The trackers' image subscription (tycho_common.image_wire) against a real master and real publishers:
rospy's, `rostopic pub`, one that sends malformed bytes, one that never answers and one that never sends."""
import io
import socket
import subprocess
import threading
import time
from xmlrpc.server import SimpleXMLRPCServer

import numpy as np
import pytest

from hostile import SilentPublisher
from tycho_common import image_wire

pytestmark = pytest.mark.integration


class Received(object):
    """What a subscription handed over: (publisher caller id, stamp, bytes) per image, and problems."""

    def __init__(self):
        self.images, self.problems, self.lock = [], [], threading.Lock()

    def on_image(self, image):
        with self.lock:
            self.images.append((image.connection_header.get('callerid'), image.header.stamp, image.encoding,
                                bytes(image.data)))
        self.subscription.release(image)

    def on_problem(self, problem):
        with self.lock:
            self.problems.append(problem)

    def wait(self, condition, timeout, what):
        deadline = time.time() + timeout
        while not condition(self):
            assert time.time() < deadline, 'timed out waiting for %s; problems: %s' % (
                what, [p.text for p in self.problems])
            time.sleep(0.05)


def subscribe(ros, topic, **options):
    import rosgraph
    from sensor_msgs.msg import Image
    received = Received()
    stopped = []
    received.subscription = image_wire.ImageSubscription(
        topic, ros.get_caller_id(), ros.get_node_uri(), rosgraph.get_master_uri(), Image._type, Image._md5sum,
        received.on_image, received.on_problem, lambda: bool(stopped), **options)
    received.subscription.start()
    received.stop = lambda: (stopped.append(1), received.subscription.stop())
    return received


def picture(ros, value, encoding='mono8', width=64, height=48):
    from sensor_msgs.msg import Image
    msg = Image(height=height, width=width, encoding=encoding, step=width, data=bytes([value]) * (width * height))
    msg.header.stamp = ros.Time(1797000000 + value, 999999999)
    return msg


def serialised(msg):
    stream = io.BytesIO()
    msg.serialize(stream)
    return stream.getvalue()


class ScriptedPublisher(object):
    """A publisher of `topic` speaking TCPROS by hand: answers requestTopic, sends its connection header
    and then the given raw messages (each: bytes, sent with a length prefix, or (claimed length, bytes)
    for a prefix that lies)."""

    def __init__(self, master_uri, topic, messages, caller_id='/scripted_publisher'):
        from sensor_msgs.msg import Image
        import xmlrpc.client
        self.messages, self.topic, self.caller_id = messages, topic, caller_id
        self.data = socket.socket()
        self.data.bind(('127.0.0.1', 0))
        self.data.listen(4)
        self.rpc = SimpleXMLRPCServer(('127.0.0.1', 0), logRequests=False, allow_none=True)
        self.rpc.register_function(lambda caller, t, protocols: [1, 'ok', ['TCPROS', '127.0.0.1',
                                                                             self.data.getsockname()[1]]],
                                   'requestTopic')
        self.uri = 'http://127.0.0.1:%d/' % self.rpc.server_address[1]
        threading.Thread(target=self.rpc.serve_forever, daemon=True).start()
        threading.Thread(target=self._serve, daemon=True).start()
        self.header = image_wire.encode_header({'callerid': caller_id, 'md5sum': Image._md5sum, 'type': Image._type,
                                                'topic': topic})
        self.master = xmlrpc.client.ServerProxy(master_uri)
        self.master.registerPublisher(caller_id, topic, Image._type, self.uri)

    def _serve(self):
        connection, _ = self.data.accept()
        length = int.from_bytes(connection.recv(4), 'little')
        while length > 0:
            length -= len(connection.recv(length))
        connection.sendall(self.header)
        for message in self.messages:
            claimed, payload = message if isinstance(message, tuple) else (len(message), message)
            connection.sendall(claimed.to_bytes(4, 'little') + payload)
        self.connection = connection

    def close(self):
        self.master.unregisterPublisher(self.caller_id, self.topic, self.uri)
        self.rpc.shutdown()
        self.data.close()


def test_images_arrive_whole_and_in_order_from_a_rospy_publisher(ros):
    from sensor_msgs.msg import Image
    import rosgraph
    topic = '/wire_test/in_order'
    publisher = ros.Publisher(topic, Image, queue_size=50)
    received = subscribe(ros, topic)
    try:
        received.wait(lambda r: publisher.get_num_connections() > 0, 10, 'the connection')
        subscribers = dict(rosgraph.Master('/wire_test').getSystemState()[1])[topic]
        assert ros.get_caller_id() in subscribers                  # the subscription shows in rostopic info
        sent = [picture(ros, k) for k in range(20)]
        for msg in sent:
            publisher.publish(msg)
            time.sleep(0.02)
        received.wait(lambda r: len(r.images) == 20, 10, '20 images')
        assert [(stamp.secs, stamp.nsecs) for _, stamp, _, _ in received.images] == [
            (m.header.stamp.secs, m.header.stamp.nsecs) for m in sent]
        assert [data for _, _, _, data in received.images] == [m.data for m in sent]
        assert not received.problems
    finally:
        received.stop()
        publisher.unregister()


def test_malformed_and_oversized_messages_are_skipped_and_reading_goes_on(ros, monkeypatch):
    import rosgraph
    monkeypatch.setattr(image_wire, 'MAX_MESSAGE', 50000)
    good = serialised(picture(ros, 3))
    short = good[:10]
    wrong_length = good[:-5]
    oversized = (80000, bytes(80000))                            # read past, not kept
    publisher = ScriptedPublisher(rosgraph.get_master_uri(), '/wire_test/malformed',
                                  [good, short, wrong_length, oversized, serialised(picture(ros, 4))])
    received = subscribe(ros, '/wire_test/malformed')
    try:
        received.wait(lambda r: len(r.images) == 2, 15, 'the two good images')
        assert [data[0] for _, _, _, data in received.images] == [3, 4]
        kinds = [p.kind for p in received.problems]
        assert kinds.count('image data') == 3, [p.text for p in received.problems]
        assert any('80000 bytes' in p.text for p in received.problems)
    finally:
        received.stop()
        publisher.close()


def test_a_second_publisher_is_reported_not_read_and_takes_over_when_the_first_goes(ros, roscore):
    from sensor_msgs.msg import Image
    topic = '/wire_test/two_publishers'
    first = ros.Publisher(topic, Image, queue_size=10)
    received = subscribe(ros, topic)
    second = None
    try:
        received.wait(lambda r: first.get_num_connections() > 0, 10, 'the first publisher')
        second = subprocess.Popen(['rostopic', 'pub', '-r', '10', '__name:=second_camera', topic, 'sensor_msgs/Image',
                                   '{header: {stamp: now}, height: 1, width: 1, encoding: mono8, step: 1, data: [7]}'],
                                  env=roscore, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        received.wait(lambda r: any(p.kind == 'second publisher' for p in r.problems), 30, 'the second publisher report')
        for k in range(10):
            first.publish(picture(ros, 1))
            time.sleep(0.05)
        received.wait(lambda r: len(r.images) >= 5, 10, 'the first publisher\'s images')
        assert {caller for caller, _, _, _ in received.images} == {ros.get_caller_id()}
        first.unregister()                                         # the first one goes: the second is read
        received.wait(lambda r: r.images[-1][0] == '/second_camera', 15, 'the second publisher\'s images')
        assert received.images[-1][3] == bytes([7])
    finally:
        received.stop()
        if second is not None:
            second.terminate()
            second.wait()


def test_a_silent_and_an_idle_publisher_do_not_starve_the_topic(ros, roscore):
    from sensor_msgs.msg import Image
    import rosgraph
    topic = '/wire_test/starved'
    silent = SilentPublisher(rosgraph.get_master_uri(), [topic], Image._type)  # never answers XML-RPC
    idle = ros.Publisher(topic, Image, queue_size=1)                           # connects, never sends
    time.sleep(0.5)
    active = subprocess.Popen(['rostopic', 'pub', '-r', '10', '__name:=active_camera', topic, 'sensor_msgs/Image',
                               '{header: {stamp: now}, height: 1, width: 1, encoding: mono8, step: 1, data: [9]}'],
                              env=roscore, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    received = subscribe(ros, topic)
    try:
        started = time.time()
        received.wait(lambda r: r.images and r.images[-1][0] == '/active_camera', 40, 'the active publisher')
        print('images from the active publisher after %.1f s; problems: %s'
              % (time.time() - started, [p.text for p in received.problems]))
        assert any(p.kind == 'image connection' and silent.uri in p.text for p in received.problems)
        assert any('sent nothing' in p.text for p in received.problems)
        assert np.frombuffer(received.images[-1][3], np.uint8).tolist() == [9]
    finally:
        received.stop()
        silent.close()
        idle.unregister()
        active.terminate()
        active.wait()
