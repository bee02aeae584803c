"""Messages published from bytes serialised beforehand, through rospy.Publisher.

genpy serialises a message field by field in Python: for the fusion's 1 500 nav_msgs/Odometry a
second at 50 tags that is most of its cost, and for a 6 MB image it copies the pixels three times.
`serialized_class(Odometry)` is a rospy data class of Odometry's type, md5sum and definition whose
instances are made from bytes built elsewhere (with numpy, all of a tick's messages at once);
rospy.Publisher publishes them as any message: its sequence numbers, its latching, its queues and its
connection bookkeeping all apply, and subscribers (rospy, roscpp, rosbag) see an ordinary Odometry.
"""
import struct

import genpy

_SEQ = struct.Struct('<I')


class _SequenceHeader(object):
    """What rospy sets on a message with a header before serialising it: the publisher's seq (and a
    frame_id it only reads)."""
    __slots__ = ('seq', 'frame_id')

    def __init__(self):
        self.seq, self.frame_id = 0, ''


def serialized_class(message_class):
    """A data class of `message_class`'s type whose instances are its serialised bytes: `cls(parts)`
    with `parts` a bytes-like object or a list of them (written one after the other, so that large
    pixel data need not be joined first). For a message with a header, the first four bytes (the
    header's seq, written as anything) are replaced by the publisher's sequence number."""
    has_header = message_class._has_header

    def __init__(self, parts):
        self.parts = parts if isinstance(parts, (list, tuple)) else [parts]
        self.header = _SequenceHeader() if has_header else None

    def serialize(self, buff):
        parts = self.parts
        if has_header:
            buff.write(_SEQ.pack(self.header.seq & 0xFFFFFFFF))
            parts = [memoryview(parts[0])[4:]] + list(parts[1:])
        for part in parts:
            buff.write(part)

    def deserialize(self, data):
        raise TypeError('%s is for publishing; subscribe with %s' % (type(self).__name__, message_class._type))

    return type('Serialized' + message_class.__name__, (genpy.Message,), {
        '__doc__': 'A %s serialised beforehand (tycho_common.serialized).' % message_class._type,
        '_type': message_class._type, '_md5sum': message_class._md5sum, '_full_text': message_class._full_text,
        '_has_header': has_header, '__slots__': ['parts', 'header'], '_slot_types': ['bytes[]', 'std_msgs/Header'],
        '__init__': __init__, 'serialize': serialize, 'deserialize': deserialize})
