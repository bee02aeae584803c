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


def _six_by_six(P, mapping):
    out = _BASE.copy()
    out[mapping[0]] = P.reshape(-1)[mapping[1]]
    return out.tolist()


def pose_covariance(P):
    return _six_by_six(P, _POSE_MAP)


def twist_covariance(P):
    return _six_by_six(P, _TWIST_MAP)
