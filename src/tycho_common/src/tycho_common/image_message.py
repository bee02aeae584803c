"""sensor_msgs/Image received through rospy with its pixels left where rospy read them.

genpy's Image.deserialize copies the pixel bytes out of the received buffer once more. ImageView is
a message class of the same type and md5sum (rospy checks both at connection, as for any message)
whose deserialize reads the header fields and keeps `data` as a view of the received bytes. It is an
ordinary rospy data class: `rospy.Subscriber(topic, ImageView, callback, buff_size=IMAGE_BUFF_SIZE)`.

A message whose fields do not fit its bytes is not an error for rospy (that would drop the
connection): it arrives with `problem` saying why, and no pixels.
"""
import collections
import struct

import genpy
from sensor_msgs.msg import Image

_UINT32 = struct.Struct('<I')
_HEADER_START = struct.Struct('<III')     # seq, stamp secs, stamp nsecs
_SIZE = struct.Struct('<II')              # height, width
_STEP = struct.Struct('<BI')              # is_bigendian, step

#: rospy's read size for image topics: above one 1620 × 1220 colour frame (5.9 MB), so that with
#: queue_size 1 a subscriber that falls behind drops stale frames instead of queueing bytes.
IMAGE_BUFF_SIZE = 1 << 24


class Stamp(collections.namedtuple('Stamp', 'secs nsecs')):
    """A header stamp as sent (nsecs not normalised: the stamp checks refuse nsecs ≥ 10⁹)."""

    def to_sec(self):
        return self.secs + self.nsecs * 1e-9


Header = collections.namedtuple('Header', 'seq stamp frame_id')


class MalformedImage(ValueError):
    pass


def _string(view, offset):
    (length,) = _UINT32.unpack_from(view, offset)
    end = offset + 4 + length
    if end > len(view):
        raise MalformedImage('a string field runs past the end of the message')
    return bytes(view[offset + 4:end]).decode('utf-8', 'replace'), end


def image_fields(view):
    """(header, height, width, encoding, is_bigendian, step, data) of one serialised sensor_msgs/Image
    (a memoryview of its bytes), `data` a view of them; MalformedImage when the fields do not fit."""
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
    return Header(seq, Stamp(secs, nsecs), frame_id), height, width, encoding, is_bigendian, step, view[start:]


class ImageView(genpy.Message):
    """A received sensor_msgs/Image: the fields of the message, `data` a read-only view of the bytes
    rospy received, `size` the bytes of the message, `problem` None or why the bytes are not an Image
    (then the other fields are left as they were)"""
    _type = Image._type
    _md5sum = Image._md5sum
    _full_text = Image._full_text
    _has_header = True
    __slots__ = ['header', 'height', 'width', 'encoding', 'is_bigendian', 'step', 'data', 'size', 'problem']
    _slot_types = ['std_msgs/Header', 'uint32', 'uint32', 'string', 'uint8', 'uint32', 'uint8[]', 'object', 'object']

    def __init__(self):
        self.header, self.height, self.width, self.encoding = Header(0, Stamp(0, 0), ''), 0, 0, ''
        self.is_bigendian, self.step, self.data, self.size, self.problem = 0, 0, b'', 0, None

    def deserialize(self, data):
        self.size = len(data)
        try:
            (self.header, self.height, self.width, self.encoding, self.is_bigendian, self.step,
             self.data) = image_fields(memoryview(data))
        except MalformedImage as error:
            self.problem = str(error)
        return self

    def serialize(self, buff):
        raise TypeError('ImageView is for receiving; publish sensor_msgs/Image')
