"""ROS messages of the simulator's frames, camera_info and ground truth."""
import math

from sensor_msgs.msg import CameraInfo, Image

from tycho_common.odometry import planar_odometry


def image_message(frame, stamp, frame_id):
    """sensor_msgs/Image (bgr8) of a uint8 H × W × 3 array."""
    msg = Image()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.height, msg.width = frame.shape[:2]
    msg.encoding = 'bgr8'
    msg.is_bigendian = 0
    msg.step = frame.shape[1] * 3
    msg.data = frame.tobytes()
    return msg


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
