"""ROS messages of the simulator's frames, camera_info and ground truth."""
import math
import struct

import cv2
import numpy as np
from sensor_msgs.msg import CameraInfo, Image


from tycho_common.odometry import planar_odometry
from tycho_common.serialized import serialized_class

_UINT, _UINT2, _UINT3, _FLAG_UINT = struct.Struct('<I'), struct.Struct('<2I'), struct.Struct('<3I'), struct.Struct('<BI')
SerializedImage = serialized_class(Image)


#: The image topics (in the camera's camera/ namespace) and encodings a simulated camera publishes, per
#: camera_output: a driver's raw images, or what image_proc makes of them.
CAMERA_TOPICS = {'raw': (('image_raw', 'bayer_rggb8'),),
                 'rectified': (('image_rect_color', 'bgr8'), ('image_rect', 'mono8'))}


def in_encoding(picture, encoding):
    """A rendered picture (bayer_rggb8 or bgr8) in `encoding` (itself, or mono8 of a bgr8 one)."""
    return cv2.cvtColor(picture, cv2.COLOR_BGR2GRAY) if encoding == 'mono8' and picture.ndim == 3 else picture


def image_parts(frame, stamp, frame_id, encoding):
    """A uint8 H × W (× channels) array as a serialised sensor_msgs/Image in `encoding` (bgr8,
    bayer_rggb8), in two parts: the fields, then a view of the pixels (published with
    tycho_common.serialized, the pixels are copied once, into rospy's buffer; genpy's serialisation
    copies a frame three times, and the arena sends 45 a second)."""
    height, width = frame.shape[:2]
    channels = frame.shape[2] if frame.ndim == 3 else 1
    name, encoding = frame_id.encode('utf-8'), encoding.encode('ascii')
    pixels = memoryview(np.ascontiguousarray(frame, np.uint8)).cast('B')
    head = b''.join([_UINT3.pack(0, stamp.secs, stamp.nsecs), _UINT.pack(len(name)), name,
                     _UINT2.pack(height, width), _UINT.pack(len(encoding)), encoding,
                     _FLAG_UINT.pack(0, width * channels), _UINT.pack(len(pixels))])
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


def camera_info_of_message(msg):
    """The camera_info dict (as tycho_sim.camera.load_camera_info's) of a sensor_msgs/CameraInfo."""
    return {'camera_name': '', 'width': int(msg.width), 'height': int(msg.height),
            'distortion_model': str(msg.distortion_model), 'D': [float(v) for v in msg.D],
            'K': [float(v) for v in msg.K], 'R': [float(v) for v in msg.R], 'P': [float(v) for v in msg.P]}


def ground_truth_message(truth, stamp):
    """nav_msgs/Odometry of a TagTruth: arena-frame pose (frame odom), body-frame twist."""
    c, s = math.cos(truth.yaw), math.sin(truth.yaw)
    twist = (c * truth.vx + s * truth.vy, -s * truth.vx + c * truth.vy, truth.omega)
    return planar_odometry(stamp, 'odom', 'base_link_%d' % truth.tag_id, truth.x, truth.y, truth.yaw,
                           twist=twist)
