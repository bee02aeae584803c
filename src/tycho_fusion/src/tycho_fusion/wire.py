"""Reading nav_msgs/Odometry straight from its serialised bytes, and writing the fusion's outputs.

The fusion node takes up to 50 tags × 3 cameras × 15 messages a second; reading the few fields it needs
from all messages of a tick at once is many times cheaper than building message objects.
"""
import collections
import math
import struct

import numpy as np

OdometryBatch = collections.namedtuple('OdometryBatch', 'readable stamp frame_id x y yaw covariance problem')
OdometryBatch.__doc__ = """Messages read at once: readable (k,) bool, stamp (k,) s, frame_id [k str], planar
pose x, y, yaw (k,), covariance (k, 3, 3) of (x, y, yaw), and problem [k str or None]: why a message
is unreadable (its numbers are then NaN) or what was done about its orientation."""

_HEADER = struct.Struct('<3I')
_LENGTH = struct.Struct('<I')
_POSE_DOUBLES = 7 + 36           # pose (position, quaternion), then its covariance
_BODY_DOUBLES = _POSE_DOUBLES + 6 + 36   # then the twist and its covariance: the message's end
_COVARIANCE_XY_YAW = (0, 1, 5, 6, 7, 11, 30, 31, 35)   # of the 6 × 6 (x y z roll pitch yaw)


def _uint32_at(data, offsets):
    """Little-endian uint32 at each of `offsets` (int64 array) in the uint8 array `data`."""
    return data[offsets[:, None] + np.arange(4)].view('<u4')[:, 0].astype(np.int64)


def _frame_names(data, starts, lengths, readable):
    """The frame_id of each message ('' if unreadable). Nearly all carry the same name: those equal to
    the first readable one are found with one comparison, the others decoded one by one."""
    names = [''] * len(starts)
    readable = np.flatnonzero(readable)
    if not len(readable):
        return names
    first = readable[0]
    length = int(lengths[first])
    common = bytes(data[starts[first] + 16:starts[first] + 16 + length])
    same = lengths[readable] == length
    if length:
        same &= (data[(starts[readable] + 16)[:, None] + np.arange(length)] == np.frombuffer(common, np.uint8)).all(axis=1)
    name = common.decode('utf-8', 'replace')
    for index in readable[same].tolist():
        names[index] = name
    for index in readable[~same].tolist():
        start = int(starts[index])
        names[index] = bytes(data[start + 16:start + 16 + int(lengths[index])]).decode('utf-8', 'replace')
    return names


def parse_odometry_batch(payloads):
    """OdometryBatch of serialised nav_msgs/Odometry messages (a list of bytes), read with a few numpy
    calls for all of them: the fusion takes up to 2250 a second."""
    k = len(payloads)
    sizes = np.fromiter(map(len, payloads), np.int64, k)
    starts = np.cumsum(sizes) - sizes
    ends = starts + sizes
    # Padding: an unreadable message is read at offset 0, which must index inside however short.
    data = np.frombuffer(b''.join(payloads) + bytes(16 + 8 * _POSE_DOUBLES), np.uint8)
    readable = sizes >= 16
    frame_length = np.where(readable, _uint32_at(data, np.where(readable, starts + 12, 0)), 0)
    child_at = starts + 16 + frame_length
    readable &= child_at + 4 <= ends
    child_length = np.where(readable, _uint32_at(data, np.where(readable, child_at, 0)), 0)
    pose_at = child_at + 4 + child_length
    readable &= pose_at + 8 * _BODY_DOUBLES == ends
    pose_at = np.where(readable, pose_at, 0)
    values = data[pose_at[:, None] + np.arange(8 * _POSE_DOUBLES)].view('<f8')
    values = np.where(readable[:, None], values, np.nan)
    stamp_words = data[np.where(readable, starts, 0)[:, None] + np.arange(4, 12)].view('<u4')
    stamp = np.where(readable, stamp_words[:, 0] + stamp_words[:, 1] * 1e-9, np.nan)

    q = values[:, 3:7]
    norm = np.sqrt(np.sum(q * q, axis=1))
    zero = readable & (norm == 0.0)
    skewed = readable & ~zero & (np.abs(norm - 1.0) > 0.01)
    q = np.where(zero[:, None], [0.0, 0.0, 0.0, 1.0], q / np.where(zero | ~readable, 1.0, norm)[:, None])
    qx, qy, qz, qw = q.T
    yaw = np.arctan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    covariance = values[:, 7:43][:, _COVARIANCE_XY_YAW].reshape(k, 3, 3)

    frame_id = _frame_names(data, starts, frame_length, readable)
    problem = [None] * k
    for index in np.flatnonzero(~readable):
        problem[index] = 'not a nav_msgs/Odometry (%d bytes)' % sizes[index]
    for index in np.flatnonzero(zero):
        problem[index] = 'orientation quaternion is all zeros; yaw 0 used'
    for index in np.flatnonzero(skewed):
        problem[index] = 'orientation quaternion not normalised (norm %.3f); normalised' % norm[index]
    return OdometryBatch(readable, stamp, frame_id, values[:, 0], values[:, 1], yaw, covariance, problem)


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


def split_stamps(stamps):
    """[(secs, nsecs)] of times in seconds, to the nanosecond nearest to each float."""
    stamps = np.asarray(stamps, np.float64)
    secs = np.floor(stamps)
    nsecs = np.rint((stamps - secs) * 1e9).astype(np.int64)   # the difference is exact: no precision lost
    carry = nsecs >= 1000000000
    return list(zip((secs.astype(np.int64) + carry).tolist(), np.where(carry, nsecs - 1000000000, nsecs).tolist()))
