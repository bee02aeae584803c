"""The fusion's outputs serialised with numpy, all of a tick's messages at once, for rospy to publish
as they are (tycho_common.serialized): genpy's field-by-field serialisation of 1 500 nav_msgs/Odometry
a second (50 tags) costs more than the rest of the fusion.

The layouts below are checked at import against genpy's own serialisation of the same messages, so a
changed message definition fails loudly here rather than sending garbage.
"""
import io
import math
import struct

import numpy as np
from nav_msgs.msg import Odometry
from tf2_msgs.msg import TFMessage

_HEADER = struct.Struct('<3I')
_LENGTH = struct.Struct('<I')
_TRANSFORM_BODY = struct.Struct('<7d')
ODOMETRY_DOUBLES = 85    # after the frame names: pose, pose covariance, twist, twist covariance
_PACKED = {}


def _pack_string(text):
    """A serialised string; the few frame names there are are packed once."""
    packed = _PACKED.get(text)
    if packed is None:
        data = text.encode('utf-8')
        packed = _PACKED[text] = _LENGTH.pack(len(data)) + data
    return packed


def odometry_bytes_batch(headers, bodies):
    """Serialised Odometry messages of [(secs, nsecs, frame_id, child_frame_id)] and their
    (k, ODOMETRY_DOUBLES) bodies (tycho_fusion.output.odometry_bodies)."""
    rows = np.ascontiguousarray(bodies, '<f8').tobytes()
    size = ODOMETRY_DOUBLES * 8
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


def _genpy_bytes(message):
    buffer = io.BytesIO()
    message.serialize(buffer)
    return buffer.getvalue()


def _check_layouts():
    """The layouts above give genpy's bytes for messages with every field distinct."""
    values = np.arange(1, ODOMETRY_DOUBLES + 1) * 0.5
    reference = Odometry()
    reference.header.stamp.secs, reference.header.stamp.nsecs = 12, 345
    reference.header.frame_id, reference.child_frame_id = 'odom', 'base_link_7'
    pose, twist = reference.pose.pose, reference.twist.twist
    (pose.position.x, pose.position.y, pose.position.z, pose.orientation.x, pose.orientation.y,
     pose.orientation.z, pose.orientation.w) = values[:7]
    reference.pose.covariance = list(values[7:43])
    (twist.linear.x, twist.linear.y, twist.linear.z, twist.angular.x, twist.angular.y,
     twist.angular.z) = values[43:49]
    reference.twist.covariance = list(values[49:85])
    if odometry_bytes_batch([(12, 345, 'odom', 'base_link_7')], values[None])[0] != _genpy_bytes(reference):
        raise ImportError('tycho_fusion.serialise: nav_msgs/Odometry (md5 %s) is not laid out as this module writes '
                          'it' % Odometry._md5sum)
    tf = TFMessage().deserialize(transforms_bytes([(3, 4, 'odom', 'base_link_1', 0.5, -0.25, 1.0)]))
    ok = (len(tf.transforms) == 1 and tf.transforms[0].child_frame_id == 'base_link_1'
          and tf.transforms[0].header.stamp.nsecs == 4
          and (tf.transforms[0].transform.translation.y, tf.transforms[0].transform.rotation.z) == (-0.25, math.sin(0.5)))
    if not ok or _genpy_bytes(tf) != transforms_bytes([(3, 4, 'odom', 'base_link_1', 0.5, -0.25, 1.0)]):
        raise ImportError('tycho_fusion.serialise: tf2_msgs/TFMessage (md5 %s) is not laid out as this module writes '
                          'it' % TFMessage._md5sum)


_check_layouts()
