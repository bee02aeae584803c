"""Messages of planar poses: the one builder of nav_msgs/Odometry used by the transformer, the fusion
and the simulator's ground truth, the matching reader, and the builders of tycho_msgs/TagPoses, of
a camera's view outline (geometry_msgs/PolygonStamped) and of a camera's pose for tf2
(geometry_msgs/TransformStamped)."""
import math

from geometry_msgs.msg import Point32, PolygonStamped, Quaternion, TransformStamped
from nav_msgs.msg import Odometry
from tycho_msgs.msg import TagPose, TagPoses


def yaw_quaternion(yaw):
    """The rotation by `yaw` (rad) about z."""
    return Quaternion(0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))


def planar_odometry(stamp, frame_id, child_frame_id, x, y, yaw, pose_covariance=None,
                    twist=None, twist_covariance=None):
    """Odometry at (x, y, z = 0) with heading `yaw` (rad).

    pose_covariance / twist_covariance: 36 numbers (row-major x y z roll pitch yaw); twist:
    (vx, vy, vyaw) in the child frame.
    """
    msg = Odometry()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.child_frame_id = child_frame_id
    msg.pose.pose.position.x = x
    msg.pose.pose.position.y = y
    msg.pose.pose.orientation = yaw_quaternion(yaw)
    if pose_covariance is not None:
        msg.pose.covariance = list(pose_covariance)
    if twist is not None:
        msg.twist.twist.linear.x, msg.twist.twist.linear.y, msg.twist.twist.angular.z = twist
    if twist_covariance is not None:
        msg.twist.covariance = list(twist_covariance)
    return msg


def yaw_of(quaternion):
    """Heading (rad, in (−π, π]) of a geometry_msgs/Quaternion (ZYX Euler yaw)."""
    q = quaternion
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def tag_poses_message(stamp, frame_id, poses, covariance):
    """tycho_msgs/TagPoses of one camera frame: `poses` [(tag id, x, y, yaw)] in `frame_id`, each with
    `covariance` (9 numbers: row-major 3 × 3 of x, y, yaw)."""
    msg = TagPoses()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.tags = [TagPose(int(tag_id), float(x), float(y), float(yaw), list(covariance))
                for tag_id, x, y, yaw in poses]
    return msg


def view_message(stamp, frame_id, outline):
    """geometry_msgs/PolygonStamped of a camera's view: `outline` [(x, y)] in `frame_id`."""
    msg = PolygonStamped()
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    msg.polygon.points = [Point32(float(x), float(y), 0.0) for x, y in outline]
    return msg


def transform_message(stamp, parent, child, position, quaternion):
    """geometry_msgs/TransformStamped of frame `child` in `parent`: `position` (3) and `quaternion`
    (x, y, z, w)."""
    msg = TransformStamped()
    msg.header.stamp, msg.header.frame_id, msg.child_frame_id = stamp, parent, child
    t, r = msg.transform.translation, msg.transform.rotation
    t.x, t.y, t.z = (float(v) for v in position)
    r.x, r.y, r.z, r.w = (float(v) for v in quaternion)
    return msg
