"""sensor_msgs/Image straight off the wire, for the trackers: each image is read into a reused buffer and
handed on as a view of it, without rospy's copies.

rospy reads a message in pieces into a growing buffer, copies it out whole, and genpy copies the pixels
once more: 6–9 ms of CPU for every 1620 × 1220 colour frame on a 2-core machine, most of what a tracker
may spend on a frame at 15 fps. Here one thread speaks the subscriber side of TCPROS for one image
topic: it registers with the master (the subscription shows in `rostopic info` as usual), connects to a
publisher and reads each message with recv_into into one of a few buffers handed round (the reader
fills one, one waits in the newest-image slot, the worker reads one), which costs the kernel's copy only.

One publisher is read at a time, the first one found: a second publisher of the topic (a bag played onto
the live system, a second driver) is reported and not read while the first is connected and sending;
once the first is gone, or has sent nothing for `idle_switch` s while another one is there, the other
one is read (publishers left before are tried last). Publishers are looked up every `rediscover` s
while none is connected, every 5 × `rediscover` s while one is (to report a second one), and at once
when the connection is lost.
"""
import collections
import socket
import struct
import threading
import time
import xmlrpc.client

from tycho_common.checks import Problem

_UINT32 = struct.Struct('<I')
_HEADER_START = struct.Struct('<III')     # seq, stamp secs, stamp nsecs
_SIZE = struct.Struct('<II')              # height, width
_STEP = struct.Struct('<BI')              # is_bigendian, step

#: Largest message read: 16384 × 16384 px (checks.MAX_IMAGE_SIDE) is far more than memory allows
#: three buffers of; 64 MB holds a 4K 16-bit colour image. Larger ones are read past, not kept.
MAX_MESSAGE = 64 * 1024 * 1024
HANDSHAKE_TIMEOUTS = 5   # reads of `timeout` s without a byte before a publisher's header is given up on
STALL_TIMEOUTS = 10      # … and within a message
XMLRPC_TIMEOUT = 5.0     # s an XML-RPC call (to the master, to a publisher) may take


class Stamp(collections.namedtuple('Stamp', 'secs nsecs')):
    """A header stamp as sent (nsecs not normalised: the stamp checks refuse nsecs ≥ 10⁹)."""

    def to_sec(self):
        return self.secs + self.nsecs * 1e-9


Header = collections.namedtuple('Header', 'seq stamp frame_id')

#: An image as read: the fields of sensor_msgs/Image, `data` a memoryview of the reader's buffer (valid
#: until the buffer is released), `connection_header` the publisher's TCPROS header.
WireImage = collections.namedtuple('WireImage', 'header height width encoding is_bigendian step data '
                                   'connection_header buffer')


class MalformedImage(ValueError):
    pass


def _string(view, offset):
    (length,) = _UINT32.unpack_from(view, offset)
    end = offset + 4 + length
    if end > len(view):
        raise MalformedImage('a string field runs past the end of the message')
    return bytes(view[offset + 4:end]).decode('utf-8', 'replace'), end


def parse_image(view, connection_header=None, buffer=None):
    """WireImage of one serialised sensor_msgs/Image (a memoryview of its bytes, without the length
    prefix); MalformedImage when its fields do not fit in it."""
    try:
        seq, secs, nsecs = _HEADER_START.unpack_from(view, 0)
        frame_id, offset = _string(view, 12)
        height, width = _SIZE.unpack_from(view, offset)
        encoding, offset = _string(view, offset + 8)
        is_bigendian, step = _STEP.unpack_from(view, offset)
        (length,) = _UINT32.unpack_from(view, offset + 5)
    except struct.error:
        raise MalformedImage('the message is shorter than an Image\'s fields')
    start = offset + 9
    if start + length != len(view):
        raise MalformedImage('its data length field (%d bytes) does not match the message (%d bytes of data)'
                             % (length, len(view) - start))
    return WireImage(Header(seq, Stamp(secs, nsecs), frame_id), height, width, encoding, is_bigendian, step,
                     view[start:], connection_header or {}, buffer)


def encode_header(fields):
    """A TCPROS connection header of {name: value}."""
    items = [('%s=%s' % kv).encode('utf-8') for kv in sorted(fields.items())]
    body = b''.join(_UINT32.pack(len(item)) + item for item in items)
    return _UINT32.pack(len(body)) + body


def decode_header(data):
    """{name: value} of a TCPROS header body (without its length prefix)."""
    fields, offset = {}, 0
    while offset + 4 <= len(data):
        (length,) = _UINT32.unpack_from(data, offset)
        offset += 4
        name, _, value = bytes(data[offset:offset + length]).decode('utf-8', 'replace').partition('=')
        fields[name] = value
        offset += length
    return fields


class BufferPool(object):
    """Reusable bytearrays: the reader takes one per message, whoever ends up with it gives it back."""

    def __init__(self):
        self._free = []
        self._lock = threading.Lock()

    def take(self, size):
        with self._lock:
            buffer = self._free.pop() if self._free else bytearray()
        if len(buffer) < size:
            buffer = bytearray(size)
        return buffer

    def give(self, buffer):
        if buffer is not None:
            with self._lock:
                if len(self._free) < 4:
                    self._free.append(buffer)


class _TimeoutTransport(xmlrpc.client.Transport):
    """XML-RPC over HTTP with a timeout: a publisher that accepts and never answers is given up on."""

    def __init__(self, timeout):
        xmlrpc.client.Transport.__init__(self)
        self._timeout = timeout

    def make_connection(self, host):
        connection = xmlrpc.client.Transport.make_connection(self, host)
        connection.timeout = self._timeout
        return connection


def server(uri, timeout=XMLRPC_TIMEOUT):
    return xmlrpc.client.ServerProxy(uri, transport=_TimeoutTransport(timeout))


class _Closed(Exception):
    """The publisher closed the connection (or it failed)."""


class ImageSubscription(object):
    """Reads `topic` (resolved name) in a daemon thread; calls on_image(WireImage) for each image and
    on_problem(Problem) for what went wrong (a malformed message, a second publisher, a refused
    connection). The receiver gives each image's buffer back with `release(image)` when done with it."""

    def __init__(self, topic, caller_id, caller_api, master_uri, type_name, md5sum, on_image, on_problem,
                 is_shutdown, rediscover=1.0, timeout=1.0, idle_switch=2.0):
        self.topic, self.caller_id, self.caller_api = topic, caller_id, caller_api
        self.master_uri, self.type_name, self.md5sum = master_uri, type_name, md5sum
        self.on_image, self.on_problem, self.is_shutdown = on_image, on_problem, is_shutdown
        self.rediscover, self.timeout, self.idle_switch = rediscover, timeout, idle_switch
        self._left = {}              # publisher URI → when it was last left
        self.pool = BufferPool()
        self.publisher = None        # XML-RPC URI of the publisher read
        self.publisher_name = None   # its caller id

    def start(self):
        thread = threading.Thread(target=self._run, name='image-reader %s' % self.topic)
        thread.daemon = True
        thread.start()

    def release(self, image):
        self.pool.give(image.buffer)

    def stop(self):
        try:
            server(self.master_uri).unregisterSubscriber(self.caller_id, self.topic,
                                                                            self.caller_api)
        except (OSError, xmlrpc.client.Error):
            pass

    def _publishers(self):
        """The topic's publishers (XML-RPC URIs), registering this subscription with the master."""
        code, message, uris = server(self.master_uri).registerSubscriber(
            self.caller_id, self.topic, self.type_name, self.caller_api)
        if code != 1:
            raise OSError('the master refused the subscription: %s' % message)
        return list(uris)

    def _run(self):
        while not self.is_shutdown():
            try:
                self._connect_and_read()
            except Exception as error:   # nothing may end the reader: report, wait, start over
                self.on_problem(Problem('image reader', 'reading %s failed (%s: %s); reconnecting'
                                        % (self.topic, type(error).__name__, error)))
                time.sleep(self.rediscover)

    def _connect_and_read(self):
        try:
            uris = self._publishers()
        except (OSError, xmlrpc.client.Error) as error:
            self.on_problem(Problem('image connection', 'cannot reach the ROS master for %s (%s)'
                                    % (self.topic, error)))
            uris = []
        # Publishers left or failed before (silent, refused, gone) are tried last, the longest ago first.
        for uri in sorted(uris, key=lambda u: self._left.get(u, -float('inf'))):
            sock = self._connect(uri)
            if sock is not None:
                self._read_from(sock, uri)
            self._left[uri] = time.monotonic()
            if sock is not None:
                return
        time.sleep(self.rediscover)

    def _connect(self, uri):
        try:
            code, message, protocol = server(uri).requestTopic(
                self.caller_id, self.topic, [['TCPROS']])
            if code != 1 or not protocol or protocol[0] != 'TCPROS':
                raise OSError('it refused: %s' % message)
            sock = socket.create_connection((protocol[1], protocol[2]), timeout=5.0)
        except (OSError, xmlrpc.client.Error, ValueError, TypeError) as error:
            self.on_problem(Problem('image connection', 'cannot subscribe to %s at %s (%s)'
                                    % (self.topic, uri, error)))
            return None
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        return sock

    def _read_from(self, sock, uri):
        try:
            sock.sendall(encode_header({'callerid': self.caller_id, 'topic': self.topic, 'md5sum': self.md5sum,
                                        'type': self.type_name, 'tcp_nodelay': '1'}))
            sock.settimeout(self.timeout)
            header = self._handshake(sock)
            if 'error' in header:
                self.on_problem(Problem('image connection', '%s at %s refused the connection: %s'
                                        % (self.topic, uri, header['error'])))
                time.sleep(self.rediscover)
                return
            self.publisher, self.publisher_name = uri, header.get('callerid', uri)
            next_lookup, last_image = time.monotonic() + self.rediscover, time.monotonic()
            while not self.is_shutdown():
                now = time.monotonic()
                if now >= next_lookup:
                    next_lookup = now + 5 * self.rediscover
                    others = self._others()
                    if others and now - last_image > self.idle_switch:
                        self.on_problem(Problem('image connection', '%s: %s sent nothing for %.0f s; reading another '
                                                'publisher of it (of %s)' % (self.topic, self.publisher_name,
                                                                             now - last_image, ', '.join(others))))
                        return
                    if others:
                        self.on_problem(Problem('second publisher', '%s: not reading %s: %s publishes this topic '
                                                '(a second publisher: a bag played onto the live system? a second '
                                                'node?)' % (self.topic, ', '.join(others), self.publisher_name)))
                if self._read_message(sock, header):
                    last_image = time.monotonic()
        except _Closed:
            pass
        finally:
            self.publisher = self.publisher_name = None
            sock.close()

    def _others(self):
        """The topic's publishers other than the one read."""
        try:
            return [u for u in self._publishers() if u != self.publisher]
        except (OSError, xmlrpc.client.Error):
            return []

    def _handshake(self, sock):
        """The publisher's connection header; a publisher that does not answer within
        HANDSHAKE_TIMEOUTS reads, or sends a header of over 1 MB, is left."""
        (length,) = _UINT32.unpack(bytes(self._exactly(sock, 4, patience=HANDSHAKE_TIMEOUTS)))
        if length > 1 << 20:
            raise _Closed()
        return decode_header(self._exactly(sock, length, patience=HANDSHAKE_TIMEOUTS))

    def _read_message(self, sock, header):
        """Reads one message (True), or times out waiting for one (False)."""
        try:
            (length,) = _UINT32.unpack(bytes(self._exactly(sock, 4, idle_ok=True)))
        except socket.timeout:
            return False
        if length > MAX_MESSAGE:
            self._skip(sock, length)
            self.on_problem(Problem('image data', '%s: skipped a message of %d bytes from %s (at most %d)'
                                    % (self.topic, length, self.publisher_name, MAX_MESSAGE)))
            return True
        buffer = self.pool.take(length)
        view = memoryview(buffer)[:length]
        self._exactly(sock, length, into=view)
        try:
            image = parse_image(view, header, buffer)
        except MalformedImage as error:
            self.pool.give(buffer)
            self.on_problem(Problem('image data', '%s: skipped a malformed image from %s: %s'
                                    % (self.topic, self.publisher_name, error)))
            return True
        self.on_image(image)
        return True

    def _exactly(self, sock, size, into=None, idle_ok=False, patience=STALL_TIMEOUTS):
        """`size` bytes from the socket (into the memoryview `into` if given). A timeout before the
        first byte raises socket.timeout when idle_ok (nothing sent: look around, then wait again);
        otherwise the publisher is left (_Closed) after `patience` timeouts in a row, or when it
        closes, or the node shuts down."""
        view = into if into is not None else memoryview(bytearray(size))
        got, stalls = 0, 0
        while got < size:
            try:
                n = sock.recv_into(view[got:], size - got)
            except socket.timeout:
                if idle_ok and got == 0:
                    raise
                stalls += 1
                if self.is_shutdown() or stalls > patience:
                    raise _Closed()
                continue
            except OSError:
                raise _Closed()
            if n == 0:
                raise _Closed()
            got, stalls = got + n, 0
        return view

    def _skip(self, sock, size):
        scratch = memoryview(bytearray(1 << 20))
        while size > 0:
            chunk = min(size, len(scratch))
            self._exactly(sock, chunk, into=scratch[:chunk])
            size -= chunk
