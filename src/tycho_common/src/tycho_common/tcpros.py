"""Receiving many small topics in one thread, as raw message bytes.

rospy gives every subscribed topic its own receiving thread and Python-level machinery per message.
The built-in fusion subscribes to 150 topics (50 tags × 3 cameras) carrying up to 2250 messages a
second: there, thread switching and rospy's per-message work cost more than the filtering. This module
speaks the subscriber side of TCPROS directly: it registers the subscriptions with the master (they
show in rostopic info as usual), asks each publisher for a TCPROS connection, and reads every socket
when the owner calls drain() — the fusion does at each of its ticks, so there is no thread to wake
per message — handing each message's bytes to a callback.
"""
import errno
import select
import socket
import struct
import time
import xmlrpc.client

_LENGTH = struct.Struct('<I')


def encode_header(fields):
    """A TCPROS connection header of {name: value}."""
    items = [('%s=%s' % kv).encode('utf-8') for kv in sorted(fields.items())]
    body = b''.join(_LENGTH.pack(len(item)) + item for item in items)
    return _LENGTH.pack(len(body)) + body


def decode_header(data):
    """{name: value} of a TCPROS header body (without its length prefix)."""
    fields, offset = {}, 0
    while offset < len(data):
        (length,) = _LENGTH.unpack_from(data, offset)
        offset += 4
        name, _, value = data[offset:offset + length].decode('utf-8', 'replace').partition('=')
        fields[name] = value
        offset += length
    return fields


def split_messages(buffer):
    """(complete message payloads, remaining bytes) of a stream buffer of length-prefixed messages."""
    messages, offset = [], 0
    while len(buffer) - offset >= 4:
        (length,) = _LENGTH.unpack_from(buffer, offset)
        if len(buffer) - offset - 4 < length:
            break
        messages.append(bytes(buffer[offset + 4:offset + 4 + length]))
        offset += 4 + length
    return messages, buffer[offset:]


class _Connection(object):
    def __init__(self, sock, key, name):
        self.sock, self.key, self.name = sock, key, name   # name: (topic, publisher URI)
        self.buffer = b''
        self.header_done = False


class RawSubscriber(object):
    """Subscribes to {topic: key} of one message type; drain() calls handle(key, payload bytes) for
    every message received since. Publishers are looked up through the master every `rediscover` s
    while a topic has none connected, every `rediscover_connected` s once all have, and at once when a
    connection is lost (a restarted publisher comes back under a new address)."""

    def __init__(self, caller_id, caller_api, master_uri, topics, type_name, md5sum, handle, log_warning,
                 rediscover=1.0, rediscover_connected=10.0):
        self.caller_id, self.caller_api = caller_id, caller_api
        self.master = xmlrpc.client.ServerProxy(master_uri)
        self.topics, self.type_name, self.md5sum = dict(topics), type_name, md5sum
        self.handle, self.log_warning = handle, log_warning
        self.rediscover, self.rediscover_connected = rediscover, rediscover_connected
        self.connections = {}            # (topic, publisher uri) → _Connection
        self.by_socket = {}
        self.poller = select.epoll()
        self._next_discovery = 0.0
        self._scratch = bytearray(1 << 16)
        self._scratch_view = memoryview(self._scratch)

    def start(self):
        for topic in self.topics:
            self.master.registerSubscriber(self.caller_id, topic, self.type_name, self.caller_api)

    def stop(self):
        for topic in self.topics:
            try:
                self.master.unregisterSubscriber(self.caller_id, topic, self.caller_api)
            except (OSError, xmlrpc.client.Error):
                pass
        for connection in list(self.connections.values()):
            self._close(connection)

    def _publishers(self):
        """{topic: [publisher XML-RPC URIs]} for our topics, from the master's system state."""
        code, _, state = self.master.getSystemState(self.caller_id)
        if code != 1:
            return {}
        out = {}
        names = {}
        for topic, nodes in state[0]:
            if topic in self.topics:
                uris = []
                for node in nodes:
                    if node not in names:
                        c, _, uri = self.master.lookupNode(self.caller_id, node)
                        names[node] = uri if c == 1 else None
                    if names[node]:
                        uris.append(names[node])
                out[topic] = uris
        return out

    def _connect(self, topic, publisher):
        code, message, protocol = xmlrpc.client.ServerProxy(publisher).requestTopic(
            self.caller_id, topic, [['TCPROS']])
        if code != 1 or not protocol or protocol[0] != 'TCPROS':
            raise OSError('publisher %s refused %s: %s' % (publisher, topic, message))
        sock = socket.create_connection((protocol[1], protocol[2]), timeout=5.0)
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        sock.sendall(encode_header({'callerid': self.caller_id, 'topic': topic, 'md5sum': self.md5sum,
                                    'type': self.type_name, 'tcp_nodelay': '1'}))
        sock.setblocking(False)
        connection = _Connection(sock, self.topics[topic], (topic, publisher))
        self.connections[(topic, publisher)] = connection
        self.by_socket[sock.fileno()] = connection
        self.poller.register(sock.fileno(), select.EPOLLIN)

    def _close(self, connection):
        self._next_discovery = 0.0
        self.connections.pop(connection.name, None)
        self.by_socket.pop(connection.sock.fileno(), None)
        try:
            self.poller.unregister(connection.sock.fileno())
        except (OSError, ValueError):
            pass
        connection.sock.close()

    def _discover(self):
        try:
            publishers = self._publishers()
        except (OSError, xmlrpc.client.Error) as error:
            self.log_warning('cannot reach the ROS master (%s)' % error)
            return
        for topic, uris in publishers.items():
            for uri in uris:
                if (topic, uri) not in self.connections:
                    try:
                        self._connect(topic, uri)
                    except (OSError, xmlrpc.client.Error) as error:
                        self.log_warning('cannot subscribe to %s at %s (%s)' % (topic, uri, error))

    def _read(self, connection):
        try:
            size = connection.sock.recv_into(self._scratch)
        except OSError as error:
            if error.errno in (errno.EAGAIN, errno.EWOULDBLOCK):
                return
            size = 0
        if not size:
            self._close(connection)
            return
        data = self._scratch_view[:size]
        if connection.header_done and not connection.buffer:
            # The usual case: whole messages, nothing left over from the last read.
            messages, rest = split_messages(data)
            connection.buffer = bytes(rest)
        else:
            connection.buffer += data
            if not connection.header_done and not self._read_header(connection):
                return
            messages, connection.buffer = split_messages(connection.buffer)
        for payload in messages:
            self.handle(connection.key, payload)

    def _read_header(self, connection):
        """Whether the connection header is complete (it is then removed from the buffer)."""
        if len(connection.buffer) < 4:
            return False
        (length,) = _LENGTH.unpack_from(connection.buffer, 0)
        if len(connection.buffer) < 4 + length:
            return False
        header = decode_header(connection.buffer[4:4 + length])
        connection.buffer = connection.buffer[4 + length:]
        connection.header_done = True
        if 'error' in header:
            self.log_warning('publisher refused the connection: %s' % header['error'])
            self._close(connection)
            return False
        return True

    def drain(self):
        """Reads everything that has arrived (and connects to new publishers when due)."""
        now = time.monotonic()
        if now >= self._next_discovery:
            self._discover()
            connected = {topic for topic, _ in self.connections}
            everything = len(connected) == len(self.topics)
            self._next_discovery = now + (self.rediscover_connected if everything else self.rediscover)
        for fileno, _ in self.poller.poll(0):
            connection = self.by_socket.get(fileno)
            if connection is not None:
                self._read(connection)


def write_to_subscribers(publisher, message_bytes):
    """Sends one serialised message to every subscriber of a rospy Publisher created with
    queue_size=None, bypassing rospy's per-message serialisation: the fusion writes 1500 messages a
    second. A connection that fails is closed, which removes it from the topic, as rospy does."""
    frame = _LENGTH.pack(len(message_bytes)) + message_bytes
    for connection in list(publisher.impl.connections):
        try:
            connection.write_data(frame)
        except Exception:   # rospy's transports raise several types on a lost subscriber
            connection.close()


def has_subscribers(publisher):
    return bool(publisher.impl.connections)
