"""The fusion's one path below rospy's public API: its outputs written straight to the subscribers'
sockets, without blocking.

At 50 tags the fusion publishes 1 500 nav_msgs/Odometry a second. Published through rospy.Publisher
(bytes serialised beforehand, tycho_common.serialized), the fusion costs twice as much: 29–30 % of one
core instead of 14.5 % with a queue per subscriber (each message handed to that subscriber's writer
thread), or 17.8 % writing synchronously, where one subscriber that stops reading stops every output
(tests/benchmarks/fusion_cost.py, same machine, same day). Here each message is sent to each
subscriber's socket without blocking. A subscriber that stops reading misses the messages its full
socket cannot take; when its socket took only part of a message, the rest is sent before anything
else once it reads again, so its stream stays whole and it is never disconnected (rospy subscribers
do not connect again by themselves).

Everything else is rospy's: the topic's registration, its connections (rospy accepts and keeps them;
this module only writes to them), and `get_num_connections`. Messages with a header get the
publisher's sequence number, as rospy gives them.
"""
import socket
import struct
import warnings

_LENGTH = struct.Struct('<I')
_SEQ = struct.Struct('<I')


class DirectPublisher(object):
    """A rospy Publisher of `message_class` on `topic` whose messages are given serialised (the bytes of
    a message, without the length prefix) and sent to every subscriber without blocking."""

    def __init__(self, rospy, topic, message_class):
        with warnings.catch_warnings():
            # queue_size None: rospy warns that publishing is then synchronous; it is not used to publish.
            warnings.simplefilter('ignore', SyntaxWarning)
            self.publisher = rospy.Publisher(topic, message_class, queue_size=None)
        self.has_header = message_class._has_header
        self.seq = 0
        self.missed = 0     # messages a subscriber could not take (its socket full)
        self.cut = 0        # messages a subscriber's socket took only part of at first
        self._pending = {}  # connection → the unsent rest of the message its socket took part of

    def get_num_connections(self):
        return self.publisher.get_num_connections()

    def publish(self, message_bytes):
        """Sends one serialised message to every subscriber that can take it now."""
        frame = bytearray(_LENGTH.pack(len(message_bytes)) + message_bytes)
        if self.has_header:
            self.seq = (self.seq + 1) & 0xFFFFFFFF
            _SEQ.pack_into(frame, 4, self.seq)
        connections = list(self.publisher.impl.connections)
        self._pending = {c: rest for c, rest in self._pending.items() if c in connections}
        for connection in connections:
            sock = getattr(connection, 'socket', None)
            try:
                if sock is None or not self._flush(connection, sock):
                    self.missed += 1
                    continue
                sent = _send(sock, frame)
            except OSError:     # the subscriber is gone: rospy drops the connection
                self._pending.pop(connection, None)
                connection.close()
                continue
            if sent == 0:
                self.missed += 1
            elif sent < len(frame):
                self.cut += 1
                self._pending[connection] = memoryview(frame)[sent:]

    def _flush(self, connection, sock):
        """Sends what is left of a message cut short on this connection; whether all of it went."""
        rest = self._pending.pop(connection, None)
        if rest is None:
            return True
        sent = _send(sock, rest)
        if sent < len(rest):
            self._pending[connection] = rest[sent:]
            return False
        return True


def _send(sock, data):
    """Bytes of `data` the socket took without blocking."""
    try:
        return sock.send(data, socket.MSG_DONTWAIT)
    except (BlockingIOError, InterruptedError):
        return 0
