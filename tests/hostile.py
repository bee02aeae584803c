"""Hostile input for the fuzz tests: messages of every kind the nodes read, wrong in every way a faulty
driver, a stale bag or a typo'd script gets them wrong — a publisher that never answers, and one that
sends whatever bytes it is given."""
import io
import math
import socket
import threading
import time
import xmlrpc.client
from xmlrpc.server import SimpleXMLRPCServer

import numpy as np

from ros_helpers import wait_for

UINT32_MAX = 2 ** 32 - 1
DAY = 86400
YEAR_2100 = 4102444800
ENCODINGS = ('mono8', 'bgr8', 'rgb8', 'bgra8', 'mono16', 'bayer_rggb8', '32FC1', '16UC3', 'jpeg', '', 'bgr8 ')


def fuzz_stamp(rng, now):
    """(secs, nsecs): mostly broken (unset, unnormalised, far ahead or behind), sometimes now."""
    secs = int(now)
    stamp = [(0, 0), (secs, UINT32_MAX), (UINT32_MAX, UINT32_MAX), (secs + DAY, 0), (YEAR_2100, 0), (secs - DAY, 0),
             (secs, int(rng.integers(0, 10 ** 9))), (secs + 1, 0), (1, 0)][int(rng.integers(0, 9))]
    return tuple(min(max(v, 0), UINT32_MAX) for v in stamp)


def fuzz_positions_data(rng, now, width=1620, height=1220):
    """The `data` of a UInt32MultiArray on a tracker topic."""
    secs, nsecs = fuzz_stamp(rng, now)
    kind = int(rng.integers(0, 6))
    if kind == 0:                                   # any length, any values
        return [secs, nsecs] + rng.integers(0, UINT32_MAX, int(rng.integers(0, 40)), dtype=np.uint64).tolist()
    markers = int(rng.integers(0, 12))
    ids = rng.choice([rng.integers(0, 50), rng.integers(50, 1000), UINT32_MAX], markers) if kind == 1 else \
        rng.integers(0, 50, markers)
    if kind in (1, 2):                              # corners anywhere, outside the image included
        corners = rng.integers(0, [UINT32_MAX, 5000, 2000][int(rng.integers(0, 3))], (markers, 8), dtype=np.uint64)
    else:                                           # plausible 10–40 px squares at random places and turns
        centre = rng.uniform([0, 0], [width, height], (markers, 2))
        side, turn = rng.uniform(10, 40, markers), rng.uniform(-math.pi, math.pi, markers)
        square = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])
        c, s = np.cos(turn), np.sin(turn)
        rotated = np.einsum('kij,cj->kci', np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2), square)
        corners = np.clip(np.rint(centre[:, None] + side[:, None, None] * rotated), 0, None).reshape(markers, 8)
        if kind == 4:                               # degenerate: collapsed, reversed or collinear
            corners = [np.repeat(corners[:, :2], 4, axis=1), corners.reshape(-1, 4, 2)[:, ::-1].reshape(-1, 8),
                       np.zeros_like(corners)][int(rng.integers(0, 3))]
        corners = corners.astype(np.uint64)
    body = np.concatenate([np.asarray(ids, np.uint64)[:, None], corners], axis=1).reshape(-1).tolist()
    if kind == 5 and body:
        body = body[:-int(rng.integers(1, 9))]      # cut short
    return [secs, nsecs] + [int(v) for v in body]


def fuzz_corners(rng, now):
    """A tycho_msgs/MarkerCorners: the markers of fuzz_positions_data as floats, then corners not
    finite or huge, a count of corners that does not match the IDs, an image size of 0 or too large."""
    from tycho_msgs.msg import MarkerCorners
    data = fuzz_positions_data(rng, now)
    body = np.asarray(data[2:][:len(data[2:]) // 9 * 9], np.float64).reshape(-1, 9)
    msg = MarkerCorners(width=1620, height=1220, ids=[int(v) for v in body[:, 0]])
    msg.header.stamp.secs, msg.header.stamp.nsecs = data[0], data[1]
    corners = body[:, 1:] + rng.uniform(-0.5, 0.5, body[:, 1:].shape)
    kind = int(rng.integers(0, 5))
    if kind == 1 and len(corners):
        corners[rng.integers(0, len(corners)), rng.integers(0, 8)] = [np.nan, np.inf, -np.inf, 1e300, -1e300][
            int(rng.integers(0, 5))]
    msg.corners = corners.reshape(-1).tolist()
    if kind == 2:
        msg.corners = msg.corners[:-int(rng.integers(1, 9))] if msg.corners else [1.0]
    if kind == 3:
        msg.width, msg.height = [(0, 1220), (1620, 0), (UINT32_MAX, UINT32_MAX), (1, 1)][int(rng.integers(0, 4))]
    return msg


def fuzz_layout(rng):
    """A random MultiArrayLayout: none, the old sub-pixel one, or labels no decoder knows (random
    text)."""
    from std_msgs.msg import MultiArrayDimension, MultiArrayLayout
    kind = int(rng.integers(0, 4))
    if kind == 0:
        return MultiArrayLayout()
    labels = ['markers', 'id x0 y0 x1 y1 x2 y2 x3 y3, corners in 1/%d px' % int(rng.integers(0, 1000))] if kind == 1 \
        else ['label-%x' % int(rng.integers(0, 2 ** 62)) for _ in range(int(rng.integers(1, 4)))]
    return MultiArrayLayout(dim=[MultiArrayDimension(label=label, size=int(rng.integers(0, 20)), stride=9)
                                 for label in labels], data_offset=int(rng.integers(0, 4)))


def fuzz_positions(rng, now):
    from std_msgs.msg import UInt32MultiArray
    return UInt32MultiArray(layout=fuzz_layout(rng) if rng.random() < 0.3 else None,
                            data=fuzz_positions_data(rng, now))


def fuzz_number(rng, low, high):
    return [float('nan'), float('inf'), -float('inf'), 1e300, -1e300, 0.0,
            float(rng.uniform(low, high))][int(rng.integers(0, 7))] if rng.random() < 0.4 else float(rng.uniform(low, high))


def fuzz_covariance(rng):
    kind = int(rng.integers(0, 5))
    if kind == 0:
        return [1e-6, 0, 0, 0, 1e-6, 0, 0, 0, 1e-6]
    if kind == 1:
        return (-np.eye(3) * 1e-6).reshape(-1).tolist()
    if kind == 2:
        return [fuzz_number(rng, -1, 1) for _ in range(9)]
    if kind == 3:
        return [1e-6, 5e-6, 0, 5e-6, 1e-6, 0, 0, 0, 1e-6]     # indefinite
    return [0.0] * 9


def fuzz_tag_poses(rng, now, ids=(0, 50)):
    """A tycho_msgs/TagPoses on a fusion input topic."""
    import rospy
    from tycho_msgs.msg import TagPose, TagPoses
    secs, nsecs = fuzz_stamp(rng, now)
    msg = TagPoses()
    msg.header.stamp = rospy.Time(min(secs, UINT32_MAX), min(nsecs, 999999999))
    msg.header.frame_id = ['odom', 'map', '', '/odom', 'odom\0', 'x' * 300][int(rng.integers(0, 6))] \
        if rng.random() < 0.3 else 'odom'
    tag_ids = rng.integers(*ids, int(rng.integers(0, 60)))
    if rng.random() < 0.1:
        tag_ids[:] = rng.choice([50, 1000, UINT32_MAX])
    msg.tags = [TagPose(int(j), fuzz_number(rng, -30, 30), fuzz_number(rng, -30, 30), fuzz_number(rng, -7, 7),
                        fuzz_covariance(rng)) for j in tag_ids]
    return msg


def fuzz_image(rng, now, noise_every=5):
    """A sensor_msgs/Image on a tracker's input: broken shapes and encodings, or (every `noise_every`
    th on average) a full 1620 × 1220 frame of random noise, the costliest thing to detect in."""
    import rospy
    from sensor_msgs.msg import Image
    secs, nsecs = fuzz_stamp(rng, now)
    msg = Image()
    msg.header.stamp = rospy.Time(min(secs, UINT32_MAX), min(nsecs, 999999999))
    if rng.random() < 1.0 / noise_every:
        msg.header.stamp = rospy.Time.from_sec(now)
        msg.width, msg.height, msg.encoding, msg.step = 1620, 1220, 'mono8', 1620
        msg.data = rng.integers(0, 256, 1620 * 1220, dtype=np.uint8).tobytes()
        return msg
    msg.encoding = ENCODINGS[int(rng.integers(0, len(ENCODINGS)))]
    msg.width, msg.height = [(0, 480), (640, 0), (64, 48), (1 << 31, 2), (3, 1 << 20), (64, 48)][int(rng.integers(0, 6))]
    msg.step = min(int(rng.choice([0, msg.width, msg.width * 3, msg.width * 4 + 1, UINT32_MAX])), UINT32_MAX)
    size = int(rng.choice([0, 100, 64 * 48, 64 * 48 * 3, 640 * 480]))
    msg.data = bytes(size)
    return msg


class SilentPublisher(object):
    """Registers with the ROS master as a publisher of `topics` at an address that accepts connections
    and never answers (a hung or hostile node)."""

    def __init__(self, master_uri, topics, type_name, caller_id='/silent_publisher'):
        self.server = socket.socket()
        self.server.bind(('127.0.0.1', 0))
        self.server.listen(64)
        self.accepted = []
        self.uri = 'http://127.0.0.1:%d/' % self.server.getsockname()[1]
        self.master, self.caller_id, self.topics = xmlrpc.client.ServerProxy(master_uri), caller_id, topics
        threading.Thread(target=self._accept, daemon=True).start()
        for topic in topics:
            self.master.registerPublisher(caller_id, topic, type_name, self.uri)

    def _accept(self):
        while True:
            try:
                connection, _ = self.server.accept()
            except OSError:
                return
            self.accepted.append(connection)     # kept open, never read from or written to

    def close(self):
        for topic in self.topics:
            self.master.unregisterPublisher(self.caller_id, topic, self.uri)
        self.server.close()
        for connection in self.accepted:
            connection.close()


def tcpros_header(fields):
    """A TCPROS connection header of {name: value}, its length prefix included."""
    items = [('%s=%s' % kv).encode('utf-8') for kv in sorted(fields.items())]
    body = b''.join(len(item).to_bytes(4, 'little') + item for item in items)
    return len(body).to_bytes(4, 'little') + body


def serialised(msg):
    """A message's bytes, as a publisher sends them (without the length prefix)."""
    buffer = io.BytesIO()
    msg.serialize(buffer)
    return buffer.getvalue()


class ScriptedPublisher(object):
    """A publisher of `topic` speaking TCPROS by hand, registered with the master: answers
    requestTopic, sends its connection header and then the given raw messages to its first subscriber
    (each: bytes, sent with a length prefix; (claimed length, bytes) for a prefix that lies; a bytearray,
    sent as it is, without a prefix: part of a message; or a function returning them, called when the
    subscriber connects), `interval` s apart; `sent` counts them. `claims`: the caller id its connection
    header gives, when it lies about its name. Once the subscriber hangs up, it stops sending."""

    def __init__(self, master_uri, topic, type_name, md5sum, messages, caller_id='/scripted_publisher', interval=0.0,
                 claims=None):
        self.messages, self.topic, self.caller_id, self.interval = messages, topic, caller_id, interval
        self.sent = 0
        self.data = socket.socket()
        self.data.bind(('127.0.0.1', 0))
        self.data.listen(4)
        self.rpc = SimpleXMLRPCServer(('127.0.0.1', 0), logRequests=False, allow_none=True)
        self.rpc.register_function(lambda caller, t, protocols: [1, 'ok', ['TCPROS', '127.0.0.1',
                                                                             self.data.getsockname()[1]]],
                                   'requestTopic')
        self.uri = 'http://127.0.0.1:%d/' % self.rpc.server_address[1]
        threading.Thread(target=self.rpc.serve_forever, daemon=True).start()
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()
        self.header = tcpros_header({'callerid': claims or caller_id, 'md5sum': md5sum, 'type': type_name,
                                     'topic': topic})
        self.master = xmlrpc.client.ServerProxy(master_uri)
        self.master.registerPublisher(caller_id, topic, type_name, self.uri)

    def _serve(self):
        connection, _ = self.data.accept()
        length = int.from_bytes(connection.recv(4), 'little')
        while length > 0:
            part = connection.recv(length)
            if not part:
                return                      # the subscriber hung up before its whole header
            length -= len(part)
        connection.sendall(self.header)
        self.connection = connection
        try:
            for message in self.messages() if callable(self.messages) else self.messages:
                if isinstance(message, bytearray):
                    connection.sendall(message)
                else:
                    claimed, payload = message if isinstance(message, tuple) else (len(message), message)
                    connection.sendall(claimed.to_bytes(4, 'little') + payload)
                self.sent += 1
                time.sleep(self.interval)   # a publisher's pace, on wall time
        except OSError:
            pass                            # the subscriber hung up

    def wait_sending(self, timeout=60.0):
        """Until its first message has gone out. The master tells the subscriber of this publisher in its
        own time: three threads send its notifications, each waiting without a timeout on the node it calls."""
        wait_for(lambda: self.sent, timeout, "%s's first subscriber (the master's publisherUpdate)" % self.caller_id)

    def thread_alive(self):
        """Whether it is still sending its messages."""
        return self.thread.is_alive()

    def close(self):
        """Gone, as a killed publisher: unregistered, its sockets closed."""
        self.master.unregisterPublisher(self.caller_id, self.topic, self.uri)
        self.rpc.shutdown()
        self.data.close()
        if getattr(self, 'connection', None) is not None:
            self.connection.close()
