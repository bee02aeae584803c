"""ROS messages of the simulator's frames, camera_info and ground truth."""
import math
import struct

import numpy as np
from sensor_msgs.msg import CameraInfo

from tycho_common.odometry import planar_odometry

_UINT, _UINT2, _UINT3, _FLAG_UINT = struct.Struct('<I'), struct.Struct('<2I'), struct.Struct('<3I'), struct.Struct('<BI')


def image_bytes(frame, stamp, frame_id, seq=0):
    """A uint8 H × W × 3 array as one serialised sensor_msgs/Image (bgr8), its 4-byte length prefix
    included: what rospy writes to a subscriber, built with one copy of the pixels (genpy's
    serialisation makes three of a 6 MB frame; the arena sends 45 a second)."""
    height, width = frame.shape[:2]
    name, encoding = frame_id.encode('utf-8'), b'bgr8'
    pixels = memoryview(np.ascontiguousarray(frame, np.uint8)).cast('B')
    head = b''.join([_UINT3.pack(seq, stamp.secs, stamp.nsecs), _UINT.pack(len(name)), name,
                     _UINT2.pack(height, width), _UINT.pack(len(encoding)), encoding, _FLAG_UINT.pack(0, width * 3),
                     _UINT.pack(len(pixels))])
    return b''.join([_UINT.pack(len(head) + len(pixels)), head, pixels])


def publish_bytes(publisher, data):
    """Hands one serialised message (image_bytes) to every connection of a rospy Publisher, as
    Publisher.publish does once it has serialised (a queued connection writes it from its own
    thread); a connection that fails is closed, which takes it off the topic."""
    for connection in list(publisher.impl.connections):
        try:
            connection.write_data(data)
        except Exception:   # rospy's transports raise several types on a lost subscriber
            connection.close()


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
