"""ROS messages of the simulator's frames, camera_info and ground truth."""
import math
import struct

import numpy as np
from sensor_msgs.msg import CameraInfo, Image


from tycho_common.odometry import planar_odometry
from tycho_common.serialized import serialized_class

_UINT, _UINT2, _UINT3, _FLAG_UINT = struct.Struct('<I'), struct.Struct('<2I'), struct.Struct('<3I'), struct.Struct('<BI')
SerializedImage = serialized_class(Image)


def image_parts(frame, stamp, frame_id):
    """A uint8 H × W × 3 array as a serialised sensor_msgs/Image (bgr8), in two parts: the fields, then
    a view of the pixels (published with tycho_common.serialized, the pixels are copied once, into
    rospy's buffer; genpy's serialisation copies a 6 MB frame three times, and the arena sends 45 a
    second)."""
    height, width = frame.shape[:2]
    name, encoding = frame_id.encode('utf-8'), b'bgr8'
    pixels = memoryview(np.ascontiguousarray(frame, np.uint8)).cast('B')
    head = b''.join([_UINT3.pack(0, stamp.secs, stamp.nsecs), _UINT.pack(len(name)), name,
                     _UINT2.pack(height, width), _UINT.pack(len(encoding)), encoding, _FLAG_UINT.pack(0, width * 3),
                     _UINT.pack(len(pixels))])
    return [head, pixels]


def camera_info_message(info, stamp, frame_id):
    """sensor_msgs/CameraInfo of a camera_info dict (tycho_sim.camera.load_camera_info)."""
    msg = CameraInfo()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.width, msg.height = info['width'], info['height']
    msg.distortion_model = info['distortion_model']
    msg.D, msg.K, msg.R, msg.P = list(info['D']), list(info['K']), list(info['R']), list(info['P'])
    return msg


def ground_truth_message(truth, stamp):
    """nav_msgs/Odometry of a TagTruth: arena-frame pose (frame odom), body-frame twist."""
    c, s = math.cos(truth.yaw), math.sin(truth.yaw)
    twist = (c * truth.vx + s * truth.vy, -s * truth.vx + c * truth.vy, truth.omega)
    return planar_odometry(stamp, 'odom', 'base_link_%d' % truth.tag_id, truth.x, truth.y, truth.yaw,
                           twist=twist)
