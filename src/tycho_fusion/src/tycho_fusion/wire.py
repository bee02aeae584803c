"""Reading nav_msgs/Odometry straight from its serialised bytes.

The fusion node takes up to 50 tags × 3 cameras × 15 messages a second; reading the few fields it needs
with one struct call each is several times cheaper than building full message objects.
"""
import collections
import math
import struct

OdometryPose = collections.namedtuple('OdometryPose', 'stamp frame_id x y yaw covariance problem')
OdometryPose.__doc__ = """stamp (s), frame_id, planar pose, 3 × 3 covariance of (x, y, yaw) as nested tuples, and a
problem text (or None) about the orientation."""

_HEADER = struct.Struct('<3I')
_LENGTH = struct.Struct('<I')
_POSE = struct.Struct('<7d36d')


def _string(buff, offset):
    (length,) = _LENGTH.unpack_from(buff, offset)
    offset += 4
    return bytes(buff[offset:offset + length]).decode('utf-8', 'replace'), offset + length


def parse_odometry(buff):
    """OdometryPose of a serialised Odometry; ValueError if the bytes are too short."""
    try:
        _, secs, nsecs = _HEADER.unpack_from(buff, 0)
        frame_id, offset = _string(buff, 12)
        _, offset = _string(buff, offset)              # child_frame_id: ignored, as robot_localization does
        values = _POSE.unpack_from(buff, offset)
    except struct.error as error:
        raise ValueError('not a nav_msgs/Odometry: %s' % error)
    qx, qy, qz, qw = values[3:7]
    problem = None
    norm = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    if norm == 0.0:
        qx, qy, qz, qw, problem = 0.0, 0.0, 0.0, 1.0, 'orientation quaternion is all zeros; yaw 0 used'
    elif abs(norm - 1.0) > 0.01:
        qx, qy, qz, qw = qx / norm, qy / norm, qz / norm, qw / norm
        problem = 'orientation quaternion not normalised (norm %.3f); normalised' % norm
    yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    c = values[7:43]     # 6 × 6 row-major; x, y, yaw are rows/columns 0, 1, 5
    covariance = ((c[0], c[1], c[5]), (c[6], c[7], c[11]), (c[30], c[31], c[35]))
    return OdometryPose(secs + nsecs * 1e-9, frame_id, values[0], values[1], yaw, covariance, problem)


_PACKED = {}


def _pack_string(text):
    """A serialised string; the few frame names there are are packed once."""
    packed = _PACKED.get(text)
    if packed is None:
        data = text.encode('utf-8')
        packed = _PACKED[text] = _LENGTH.pack(len(data)) + data
    return packed


_TRANSFORM_BODY = struct.Struct('<7d')


def odometry_bytes_batch(headers, bodies):
    """Serialised Odometry messages of [(secs, nsecs, frame_id, child_frame_id)] and their (k, 85)
    bodies (tycho_fusion.output.odometry_bodies)."""
    rows = bodies.astype('<f8').tobytes()
    size = 85 * 8
    return [b''.join((_HEADER.pack(0, secs, nsecs), _pack_string(frame_id), _pack_string(child),
                      rows[k * size:(k + 1) * size]))
            for k, (secs, nsecs, frame_id, child) in enumerate(headers)]


def transforms_bytes(transforms):
    """Serialised tf2_msgs/TFMessage of [(secs, nsecs, frame_id, child_frame_id, x, y, yaw)]."""
    parts = [_LENGTH.pack(len(transforms))]
    for secs, nsecs, frame_id, child, x, y, yaw in transforms:
        parts += [_HEADER.pack(0, secs, nsecs), _pack_string(frame_id), _pack_string(child),
                  _TRANSFORM_BODY.pack(x, y, 0.0, 0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))]
    return b''.join(parts)


def preserialized(message_class):
    """A subclass of `message_class` whose instances publish given bytes as they are (rospy calls
    serialize(); it must not touch a header)."""
    class PreSerialized(message_class):
        __slots__ = ('data_bytes',)
        _has_header = False

        def __init__(self, data_bytes):
            self.data_bytes = data_bytes

        def serialize(self, buff):
            buff.write(self.data_bytes)
    PreSerialized.__name__ = 'PreSerialized' + message_class.__name__
    return PreSerialized
