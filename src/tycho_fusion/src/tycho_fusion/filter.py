"""Planar Kalman filters for many tags at once: the maths of the built-in fusion.

The state of each tag is robot_localization's 15-dimensional state restricted to the plane, which is
all two_d_mode leaves free: x, y, yaw (world frame), vx, vy, vyaw and ax, ay (body frame). z, roll,
pitch and their rates are 0 by construction (robot_localization pins them with 2-D measurements of
variance 1e-6). The motion model is robot_localization's (docs/fusion.md) in 2-D:

    x += (cos ψ vx − sin ψ vy) Δt + ½ (cos ψ ax − sin ψ ay) Δt²
    y += (sin ψ vx + cos ψ vy) Δt + ½ (sin ψ ax + cos ψ ay) Δt²
    ψ += vyaw Δt,  vx += ax Δt,  vy += ay Δt

with process noise Q·Δt. With alpha = 0.001 the UKF's sigma points sit within 0.4 % of a standard
deviation of the mean, so its unscented transform is the first-order linearisation: this filter is
the extended Kalman filter of the same model. It departs from robot_localization where that fails:
the update uses the full K (P_zz + R) Kᵀ (Joseph form), so the covariance reflects the measurements
(robot_localization's stays near Q·Δt); the mean yaw is propagated, never averaged on the circle, so
it cannot flip by π however large its variance (robot_localization's yaw flip); covariances stay
symmetric positive definite.

Everything is vectorised over tags: `rows` selects the tags a call works on.
"""
import numpy as np

N = 8
X, Y, YAW, VX, VY, VYAW, AX, AY = range(N)
POSE = (X, Y, YAW)
VELOCITY = (VX, VY, VYAW)
#: Where the planar state sits in robot_localization's 15-entry order.
FULL_INDEX = (0, 1, 5, 6, 7, 11, 12, 13)
VARIANCE_FLOOR = 1e-9        # robot_localization's floor on measurement variances
LARGE_STEP = 1e5             # s; robot_localization replaces such a step (bag replay) by 0.01 s
_IDENTITY = np.eye(N)


def inverse(S):
    """Inverses of a stack (k, m, m) of small symmetric matrices. m ≤ 3 by explicit cofactors: the
    fusion runs thousands of these a second, and LAPACK's per-call overhead (and its thread pool,
    which spins) would cost far more than the arithmetic."""
    m = S.shape[-1]
    if m == 1:
        return 1.0 / S
    if m == 2:
        a, b, c, d = S[:, 0, 0], S[:, 0, 1], S[:, 1, 0], S[:, 1, 1]
        out = np.stack([np.stack([d, -b], -1), np.stack([-c, a], -1)], -2)
        return out / (a * d - b * c)[:, None, None]
    if m == 3:
        a = S
        cof = np.empty_like(S)
        cof[:, 0, 0] = a[:, 1, 1] * a[:, 2, 2] - a[:, 1, 2] * a[:, 2, 1]
        cof[:, 0, 1] = a[:, 0, 2] * a[:, 2, 1] - a[:, 0, 1] * a[:, 2, 2]
        cof[:, 0, 2] = a[:, 0, 1] * a[:, 1, 2] - a[:, 0, 2] * a[:, 1, 1]
        cof[:, 1, 0] = a[:, 1, 2] * a[:, 2, 0] - a[:, 1, 0] * a[:, 2, 2]
        cof[:, 1, 1] = a[:, 0, 0] * a[:, 2, 2] - a[:, 0, 2] * a[:, 2, 0]
        cof[:, 1, 2] = a[:, 0, 2] * a[:, 1, 0] - a[:, 0, 0] * a[:, 1, 2]
        cof[:, 2, 0] = a[:, 1, 0] * a[:, 2, 1] - a[:, 1, 1] * a[:, 2, 0]
        cof[:, 2, 1] = a[:, 0, 1] * a[:, 2, 0] - a[:, 0, 0] * a[:, 2, 1]
        cof[:, 2, 2] = a[:, 0, 0] * a[:, 1, 1] - a[:, 0, 1] * a[:, 1, 0]
        det = a[:, 0, 0] * cof[:, 0, 0] + a[:, 0, 1] * cof[:, 1, 0] + a[:, 0, 2] * cof[:, 2, 0]
        return cof / det[:, None, None]
    return np.linalg.inv(S)


def wrap(angle):
    """Angles into [−π, π)."""
    return (np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi


class FilterBank(object):
    """States x (n, 8) and covariances P (n, 8, 8) of n tags."""

    def __init__(self, n, process_noise, initial_covariance):
        """process_noise Q and initial_covariance: 8 × 8 (see planar_part)."""
        self.Q = np.asarray(process_noise, np.float64).reshape(N, N)
        self.p0 = np.asarray(initial_covariance, np.float64).reshape(N, N)
        self.x = np.zeros((n, N))
        self.P = np.tile(self.p0, (n, 1, 1))

    def reset(self, rows):
        self.x[rows] = 0.0
        self.P[rows] = self.p0

    def predict(self, rows, dt):
        """Moves tags `rows` forward by dt (array, s; ≤ 0 leaves them unchanged)."""
        self.x[rows], self.P[rows] = self.predicted(rows, dt)

    def predicted(self, rows, dt):
        """(x, P) of tags `rows` moved forward by dt, without changing the filters."""
        rows = np.asarray(rows)
        dt = np.where(np.asarray(dt, np.float64) > LARGE_STEP, 0.01, np.maximum(dt, 0.0))
        x = self.x[rows]
        c, s = np.cos(x[:, YAW]), np.sin(x[:, YAW])
        vx, vy, ax, ay = x[:, VX], x[:, VY], x[:, AX], x[:, AY]
        half = 0.5 * dt * dt
        new = x.copy()
        new[:, X] += (c * vx - s * vy) * dt + (c * ax - s * ay) * half
        new[:, Y] += (s * vx + c * vy) * dt + (s * ax + c * ay) * half
        new[:, YAW] = wrap(x[:, YAW] + x[:, VYAW] * dt)
        new[:, VX] += ax * dt
        new[:, VY] += ay * dt
        F = np.empty((len(rows), N, N))
        F[:] = _IDENTITY
        F[:, X, YAW] = (-s * vx - c * vy) * dt + (-s * ax - c * ay) * half
        F[:, X, VX], F[:, X, VY], F[:, X, AX], F[:, X, AY] = c * dt, -s * dt, c * half, -s * half
        F[:, Y, YAW] = (c * vx - s * vy) * dt + (c * ax - s * ay) * half
        F[:, Y, VX], F[:, Y, VY], F[:, Y, AX], F[:, Y, AY] = s * dt, c * dt, s * half, c * half
        F[:, YAW, VYAW] = dt
        F[:, VX, AX] = dt
        F[:, VY, AY] = dt
        P = F @ self.P[rows] @ F.transpose(0, 2, 1) + self.Q * dt[:, None, None]
        return new, 0.5 * (P + P.transpose(0, 2, 1))

    def correct(self, rows, indices, z, R, angles=()):
        """Fuses measurements z (k, m) of state `indices` (m) with covariances R (k, m, m) into tags
        `rows` (k); `angles`: positions in `indices` holding angles (innovations wrapped)."""
        rows, indices = np.asarray(rows), list(indices)
        R = np.array(R, np.float64)
        diagonal = np.arange(len(indices))
        R[:, diagonal, diagonal] = np.maximum(np.abs(R[:, diagonal, diagonal]), VARIANCE_FLOOR)
        x, P = self.x[rows], self.P[rows]
        innovation = np.asarray(z, np.float64) - x[:, indices]
        for k in angles:
            innovation[:, k] = wrap(innovation[:, k])
        PHt = P[:, :, indices]                                   # (k, 8, m)
        S = PHt[:, indices, :] + R                               # (k, m, m)
        K = PHt @ inverse(S)
        x = x + np.einsum('kij,kj->ki', K, innovation)
        x[:, YAW] = wrap(x[:, YAW])
        # Joseph form (I − KH) P (I − KH)ᵀ + K R Kᵀ, multiplied out: P − K PHtᵀ − PHt Kᵀ + K S Kᵀ
        # (exact for any K; the products are 8 × m, not 8 × 8).
        KPH = K @ PHt.transpose(0, 2, 1)
        P = P - KPH - KPH.transpose(0, 2, 1) + (K @ S) @ K.transpose(0, 2, 1)
        self.x[rows] = x
        self.P[rows] = 0.5 * (P + P.transpose(0, 2, 1))

    def initialise(self, rows, z, R):
        """Starts tags `rows` at absolute poses z (k, 3: x, y, yaw) with pose covariances R (k, 3, 3)."""
        rows = np.asarray(rows)
        self.reset(rows)
        self.x[rows[:, None], list(POSE)] = z
        self.x[rows, YAW] = wrap(self.x[rows, YAW])
        R = np.array(R, np.float64)
        diagonal = np.arange(3)
        R[:, diagonal, diagonal] = np.maximum(np.abs(R[:, diagonal, diagonal]), VARIANCE_FLOOR)
        for a, i in enumerate(POSE):
            for b, j in enumerate(POSE):
                self.P[rows, i, j] = R[:, a, b]

    def freeze(self, rows):
        """Stops tags `rows` moving: velocities and accelerations to zero (their variances kept)."""
        self.x[np.asarray(rows)[:, None], [VX, VY, VYAW, AX, AY]] = 0.0


def planar_part(matrix15):
    """The planar 8 × 8 block of a robot_localization 15 × 15 matrix (or of its 15 diagonal values)."""
    m = np.asarray(matrix15, np.float64)
    if m.size == 15:
        m = np.diag(m.reshape(15))
    m = m.reshape(15, 15)
    return m[np.ix_(FULL_INDEX, FULL_INDEX)]
