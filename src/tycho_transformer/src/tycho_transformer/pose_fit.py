"""A camera's pose in the arena from the calibration board: once where it defines the arena frame (its
tag centres' arena coordinates are known), and at other places in the view, where it lay still but
nobody measured where ("placements").

Why placements: the board alone, a 0.3 m target seen from 2.5–3 m, fixes where the camera is and where
it points, but barely how it is tilted — a tilt and a shift of the camera move a small board's image
alike, and the error they leave grows with the square of the distance from the board (millimetres at
the edges of the view). The board elsewhere in the view measures the perspective there: a tilted
camera sees it larger where it is nearer. Each placement adds three unknowns (x, y and yaw on the
board's plane) and eighteen measurements (its nine tag centres).

Why tag centres, not marker corners: a detector finds a small marker's corners a little inside the
true ones, by an amount that depends on blur, motion and the place in the image (0.6–2.5 % of a
16–20 px side on the simulated cameras) — enough to read as tilt — while the centre of the four
corners stays put (within 0.01 px on average).

The fit is a least-squares adjustment of every centre's reprojection error (Gauss–Newton, each
placement's unknowns eliminated per placement: one 6 × 6 system per iteration), started from
OpenCV's planar PnP (IPPE) of the reference — both of IPPE's solutions, keeping the better fit.
"""
import collections
import math

import cv2
import numpy as np

from tycho_common.camera_model import CameraModel

PoseFit = collections.namedtuple('PoseFit', 'model reference_px placements_px reference_mm view_error_mm placements')
PoseFit.__doc__ = """A fitted camera: model (CameraModel); RMS reprojection errors of the reference's
and of the placements' points (px); RMS distance on the board's plane between the reference's points
as the model sees them and where they are (mm); view_error_mm: the largest 1-σ position error the
fit's own uncertainty leaves anywhere in the image on the tag plane; the placements used."""

GRID = (4, 3)                 # cells across and down the image for the coverage of the placements
ITERATIONS = 30
HEIGHT_HELD_M = 1e-6          # the optical centre's height, when held, counts as a pixel's error per this many m


def _small_rotation(w):
    rotation, _ = cv2.Rodrigues(np.asarray(w, np.float64).reshape(3, 1))
    return rotation


def _moved(camera, delta):
    """(rotation, translation) moved by `delta` (6): a turn about the camera's centre and a shift, both
    in the camera frame."""
    rotation, translation = camera
    turn = _small_rotation(delta[:3])
    return turn @ rotation, turn @ translation + delta[3:]


class _Problem(object):
    """The unknowns: the camera (rotation, translation) and each placement's (x, y, yaw) on the plane
    z = height; `local` (K, 2): the pattern's points in its own frame; `centre_height`: the optical
    centre's height to hold (one more residual), or None."""

    def __init__(self, matrix, height, reference_points, reference_pixels, placements, local, centre_height=None):
        self.matrix, self.height, self.local = matrix, height, local
        self.reference_points, self.reference_pixels = reference_points, reference_pixels
        self.placements, self.centre_height = placements, centre_height

    def project(self, camera, points):
        rotation, translation = camera
        image = (points @ rotation.T + translation) @ self.matrix.T
        return image[..., :2] / image[..., 2:]

    def on_plane(self, poses):
        c, s = np.cos(poses[:, 2:3]), np.sin(poses[:, 2:3])
        x = self.local[:, 0] * c - self.local[:, 1] * s + poses[:, :1]
        y = self.local[:, 0] * s + self.local[:, 1] * c + poses[:, 1:2]
        return np.stack([x, y, np.full(x.shape, self.height)], axis=-1)

    def residuals(self, camera, poses):
        reference = (self.project(camera, self.reference_points) - self.reference_pixels).reshape(-1)
        if self.centre_height is not None:
            rotation, translation = camera
            held = ((-rotation.T @ translation)[2] - self.centre_height) / HEIGHT_HELD_M
            reference = np.append(reference, held)
        placed = (self.project(camera, self.on_plane(poses)) - self.placements).reshape(len(poses), 2 * len(self.local))
        return reference, placed

    def initial_poses(self, camera):
        """Each placement's (x, y, yaw): its points back-projected through the camera, fitted rigidly."""
        model = CameraModel(self.matrix, camera[0], camera[1], (1, 1), self.height)
        seen = model.arena_from_pixels(self.placements)
        local = self.local - self.local.mean(axis=0)
        centred = seen - seen.mean(axis=1, keepdims=True)
        yaw = np.arctan2(np.sum(local[:, 0] * centred[..., 1] - local[:, 1] * centred[..., 0], axis=1),
                         np.sum(local[:, 0] * centred[..., 0] + local[:, 1] * centred[..., 1], axis=1))
        c, s = np.cos(yaw), np.sin(yaw)
        mean = self.local.mean(axis=0)
        origin = seen.mean(axis=1) - np.column_stack([c * mean[0] - s * mean[1], s * mean[0] + c * mean[1]])
        return np.column_stack([origin, yaw])

    def solve(self, camera, poses, iterations=ITERATIONS):
        """Gauss–Newton from (camera, poses); (camera, poses, cost, covariance of the camera's 6
        parameters per unit variance of a point)."""
        step = 1e-7
        covariance = None
        for _ in range(iterations):
            r_ref, r_pl = self.residuals(camera, poses)
            jc_ref, jc_pl = np.empty((len(r_ref), 6)), np.empty(r_pl.shape + (6,))
            for k in range(6):
                delta = np.zeros(6)
                delta[k] = step
                ref, pl = self.residuals(_moved(camera, delta), poses)
                jc_ref[:, k], jc_pl[..., k] = (ref - r_ref) / step, (pl - r_pl) / step
            jp = np.empty(r_pl.shape + (3,))
            for k in range(3):
                shifted = poses.copy()
                shifted[:, k] += step
                jp[..., k] = (self.residuals(camera, shifted)[1] - r_pl) / step
            A = jc_ref.T @ jc_ref + np.einsum('sik,sil->kl', jc_pl, jc_pl)
            b = jc_ref.T @ r_ref + np.einsum('sik,si->k', jc_pl, r_pl)
            B = np.einsum('sik,sil->skl', jc_pl, jp)
            C_inv = np.linalg.inv(np.einsum('sik,sil->skl', jp, jp) + np.eye(3) * 1e-12)
            bp = np.einsum('sik,si->sk', jp, r_pl)
            BC = np.einsum('skl,slm->skm', B, C_inv)
            reduced = A - np.einsum('skm,snm->kn', BC, B)
            delta_c = np.linalg.solve(reduced, -b + np.einsum('skm,sm->k', BC, bp))
            delta_p = -np.einsum('skl,sl->sk', C_inv, bp + np.einsum('skl,k->sl', B, delta_c))
            camera, poses = _moved(camera, delta_c), poses + delta_p
            covariance = np.linalg.inv(reduced)
            if np.abs(delta_c[:3]).max() < 1e-10 and np.abs(delta_c[3:]).max() < 1e-9:
                break
        r_ref, r_pl = self.residuals(camera, poses)
        return camera, poses, float(r_ref @ r_ref + np.sum(r_pl * r_pl)), covariance


def _view_error(model, covariance, grid=9):
    """Largest 1-σ plane position error (m) over a grid of the image, for a covariance (6 × 6) of the
    camera's parameters as _moved takes them."""
    width, height = model.size
    pixels = np.array([[u, v] for u in np.linspace(0, width - 1, grid) for v in np.linspace(0, height - 1, grid)])
    base = model.arena_from_pixels(pixels).reshape(-1)
    jacobian = np.empty((len(base), 6))
    for k in range(6):
        delta = np.zeros(6)
        delta[k] = 1e-7
        rotation, translation = _moved((model.rotation, model.translation), delta)
        moved = CameraModel(model.matrix, rotation, translation, model.size, model.tag_height)
        jacobian[:, k] = (moved.arena_from_pixels(pixels).reshape(-1) - base) / 1e-7
    per_point = np.einsum('ik,kl,il->i', jacobian, covariance, jacobian).reshape(-1, 2).sum(axis=1)
    return float(np.sqrt(per_point.max()))


def coverage(points, size, grid=GRID):
    """Which cells of a grid over the image (grid[1] × grid[0] bools) hold one of `points` (…, 2)."""
    cells = np.zeros((grid[1], grid[0]), bool)
    points = np.asarray(points, np.float64).reshape(-1, 2)
    col = np.clip((points[:, 0] / size[0] * grid[0]).astype(int), 0, grid[0] - 1)
    row = np.clip((points[:, 1] / size[1] * grid[1]).astype(int), 0, grid[1] - 1)
    cells[row, col] = True
    return cells


def fit_camera_pose(matrix, size, plane_height, tag_height, reference_points, reference_pixels, placements, local,
                    centre_height=None):
    """PoseFit of a camera with rectified pinhole `matrix` (3 × 3) and images of `size`: from
    reference_points (M, 3) of the arena frame on the plane z = plane_height seen at reference_pixels
    (M, 2), and placements (S, K, 2): the pixels of a pattern whose points lie at `local` (K, 2) in its
    own frame, somewhere on that plane; the model's tag plane at tag_height. With `centre_height`, the
    optical centre is held at that height (m, arena frame). None if PnP finds no pose."""
    matrix = np.asarray(matrix, np.float64)
    reference_points = np.asarray(reference_points, np.float64).reshape(-1, 3)
    reference_pixels = np.asarray(reference_pixels, np.float64).reshape(-1, 2)
    local = np.asarray(local, np.float64).reshape(-1, 2)
    placements = np.asarray(placements, np.float64).reshape(-1, len(local), 2)
    # IPPE wants the plane at z = 0: solved there, then lifted to the plane's height.
    flat = reference_points - (0.0, 0.0, plane_height)
    ok, rvecs, tvecs, _ = cv2.solvePnPGeneric(flat, reference_pixels, matrix, None, flags=cv2.SOLVEPNP_IPPE)
    if not ok or not len(rvecs):
        return None
    problem = _Problem(matrix, plane_height, reference_points, reference_pixels, placements, local, centre_height)
    best = None
    for rvec, tvec in zip(rvecs, tvecs):
        rotation = _small_rotation(rvec)
        camera = (rotation, np.asarray(tvec, np.float64).reshape(3) - rotation @ (0.0, 0.0, plane_height))
        solved = problem.solve(camera, problem.initial_poses(camera))
        if np.isfinite(solved[2]) and (best is None or solved[2] < best[2]):
            best = solved
    (rotation, translation), poses, cost, covariance = best
    r_ref, r_pl = problem.residuals((rotation, translation), poses)
    r_ref = r_ref[:2 * len(reference_pixels)]           # the reprojection errors alone
    model = CameraModel(matrix, rotation, translation, size, tag_height)
    variance = cost / max(len(r_ref) + r_pl.size - 6 - poses.size, 1)
    seen = model.arena_from_pixels(reference_pixels, plane_height)
    reference_mm = 1e3 * math.sqrt(np.mean(np.sum(np.square(seen - reference_points[:, :2]), axis=1)))
    return PoseFit(model, math.sqrt(np.mean(r_ref ** 2) * 2), math.sqrt(np.mean(r_pl ** 2) * 2) if r_pl.size else 0.0,
                   reference_mm, 1e3 * _view_error(model, covariance * variance), len(poses))
