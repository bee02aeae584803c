"""The fused estimates as robot_localization publishes them: nav_msgs/Odometry with pose and twist
covariances (6 × 6, x y z roll pitch yaw), z, roll and pitch held at 0 with two_d_mode's variance, and
the matching TF."""
import numpy as np
from nav_msgs.msg import Odometry
from tf2_msgs.msg import TFMessage

from tycho_fusion.filter import N, POSE, VELOCITY, X, Y, YAW
from tycho_fusion.serialise import odometry_bytes_batch, transforms_bytes
from tycho_fusion.wire import DirectPublisher

TWO_D_VARIANCE = 1e-6
_SIX = (0, 1, 5)          # where x, y, yaw (and vx, vy, vyaw) sit in a 6 × 6 covariance
_BASE = np.diag([TWO_D_VARIANCE] * 6).reshape(-1)


def _flat_indices(state_indices):
    """(positions in the flat 6 × 6, positions in the flat 8 × 8) of the copied block."""
    targets = [6 * a + b for a in _SIX for b in _SIX]
    sources = [N * i + j for i in state_indices for j in state_indices]
    return np.array(targets), np.array(sources)


_POSE_MAP = _flat_indices(POSE)
_TWIST_MAP = _flat_indices(VELOCITY)


def _flat_block(mapping, P):
    """The 6 × 6 covariances (k, 36) of a stack of 8 × 8 covariances (k, 8, 8)."""
    out = np.empty((len(P), 36))
    out[:] = _BASE
    out[:, mapping[0]] = P.reshape(len(P), -1)[:, mapping[1]]
    return out


def odometry_bodies(states, covariances):
    """(k, 85) float64: for each estimate, the doubles of an Odometry after its frame names — pose
    (position, quaternion), pose covariance, twist, twist covariance — all at once."""
    states = np.asarray(states, np.float64)
    yaw = states[:, POSE[2]]
    body = np.zeros((len(states), 85))
    body[:, 0], body[:, 1] = states[:, POSE[0]], states[:, POSE[1]]
    body[:, 5], body[:, 6] = np.sin(yaw / 2.0), np.cos(yaw / 2.0)
    body[:, 7:43] = _flat_block(_POSE_MAP, covariances)
    body[:, 43], body[:, 44], body[:, 48] = states[:, VELOCITY[0]], states[:, VELOCITY[1]], states[:, VELOCITY[2]]
    body[:, 49:85] = _flat_block(_TWIST_MAP, covariances)
    return body


def split_stamps(stamps):
    """[(secs, nsecs)] of times in seconds, to the nanosecond nearest to each float."""
    stamps = np.asarray(stamps, np.float64)
    secs = np.floor(stamps)
    nsecs = np.rint((stamps - secs) * 1e9).astype(np.int64)   # the difference is exact: no precision lost
    carry = nsecs >= 1000000000
    return list(zip((secs.astype(np.int64) + carry).tolist(), np.where(carry, nsecs - 1000000000, nsecs).tolist()))


def fused_odometry_bytes(config, estimates):
    """The serialised /epuck_<j>/odometry/filtered messages of Estimates."""
    stamps = split_stamps([e.stamp for e in estimates])
    bodies = odometry_bodies([e.state for e in estimates], np.array([e.covariance for e in estimates]))
    return odometry_bytes_batch([stamp + (config.world_frame, '%s_%d' % (config.base_link_prefix, e.tag_id))
                                 for stamp, e in zip(stamps, estimates)], bodies)


class FusedPublisher(object):
    """Publishes a tick's Estimates: /epuck_<j>/odometry/filtered for each tag that has a subscriber,
    and one /tf message with all of them, serialised all at once (tycho_fusion.serialise) and sent
    without blocking (tycho_fusion.wire)."""

    def __init__(self, rospy, config, tags):
        self.config = config
        self.odometry = {j: DirectPublisher(rospy, '/epuck_%d/odometry/filtered' % j, Odometry) for j in tags}
        self.tf = DirectPublisher(rospy, '/tf', TFMessage) if config.publish_tf else None

    @property
    def missed(self):
        """Messages a subscriber could not take (its socket full), all topics."""
        return sum(p.missed for p in self.odometry.values()) + (self.tf.missed if self.tf is not None else 0)

    def publish(self, estimates):
        if not estimates:
            return
        wanted = [e for e in estimates if self.odometry[e.tag_id].get_num_connections()]
        if wanted:
            for e, data in zip(wanted, fused_odometry_bytes(self.config, wanted)):
                self.odometry[e.tag_id].publish(data)
        if self.tf is not None and self.tf.get_num_connections():
            self.tf.publish(transforms_bytes(
                [stamp + (self.config.world_frame, '%s_%d' % (self.config.base_link_prefix, e.tag_id), e.state[X],
                          e.state[Y], e.state[YAW])
                 for stamp, e in zip(split_stamps([e.stamp for e in estimates]), estimates)]))
