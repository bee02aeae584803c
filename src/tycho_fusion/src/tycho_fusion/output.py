"""The fused estimate as robot_localization publishes it: pose and twist covariances (6 × 6, x y z
roll pitch yaw), z, roll and pitch held at 0 with two_d_mode's variance."""
import numpy as np

from tycho_fusion.filter import N, POSE, VELOCITY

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
