"""A camera's pose in the arena from what it sees: the calibration board at a known place (its corners'
arena coordinates) and markers of known size anywhere else on the tag plane (robots' tags, or the
board carried elsewhere), whose places are unknown.

Why both: the board alone, a 0.35 m target seen from 2.5–3 m, fixes where the camera is and where it
points, but barely how it is tilted — a tilt and a shift of the camera move a small board's image
alike, and the error they leave grows with the square of the distance from the board (millimetres at
the edges of the view). Markers spread over the image measure the perspective everywhere: a tilted
camera sees them larger where it is nearer the plane. Each marker sighting adds three unknowns (its
x, y and yaw on the plane) and eight measurements.

The fit is a least-squares adjustment of every corner's reprojection error (Gauss–Newton, with each
sighting's unknowns eliminated per sighting: one 6 × 6 system per iteration), started from OpenCV's
planar PnP (IPPE) of the board — both of IPPE's solutions, keeping the better fit — with a second pass
without the sightings that fit badly (a misread marker, a marker half hidden).
"""
import collections
import math

import cv2
import numpy as np

from tycho_common.board import marker_corners_local
from tycho_common.camera_model import CameraModel

PoseFit = collections.namedtuple('PoseFit', 'model reference_px sightings_px reference_mm view_error_mm sightings '
                                            'dropped')
PoseFit.__doc__ = """A fitted camera: model (CameraModel); RMS reprojection errors of the board's and
of the sightings' corners (px); RMS distance on the tag plane between the board's corners as the model
sees them and where they are (mm); view_error_mm: the largest 1-σ position error the fit's own
uncertainty leaves anywhere in the image on the tag plane; the sightings used and dropped."""

GRID = (4, 3)                 # cells across and down the image for the coverage of the sightings
ITERATIONS = 30
OUTLIER_PX = 1.0              # a sighting whose corners fit worse than this (RMS) and …
OUTLIER_FACTOR = 4.0          # … than this many times the median sighting is dropped before the final pass


def _small_rotation(w):
    rotation, _ = cv2.Rodrigues(np.asarray(w, np.float64).reshape(3, 1))
    return rotation


def _square_corners(poses, local):
    """(S, 4, 2) plane corners of squares at poses (S, 3): x, y, yaw; `local` (4, 2) corners at yaw 0."""
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    x = local[:, 0] * c[:, None] - local[:, 1] * s[:, None] + poses[:, :1]
    y = local[:, 0] * s[:, None] + local[:, 1] * c[:, None] + poses[:, 1:2]
    return np.stack([x, y], axis=-1)


class _Problem(object):
    def __init__(self, matrix, height, reference_points, reference_pixels, squares, local):
        self.matrix, self.height, self.local = matrix, height, local
        self.reference_points, self.reference_pixels = reference_points, reference_pixels
        self.squares = squares

    def project(self, rotation, translation, points):
        cam = points @ rotation.T + translation
        image = cam @ self.matrix.T
        return image[..., :2] / image[..., 2:]

    def on_plane(self, poses):
        corners = _square_corners(poses, self.local)
        return np.concatenate([corners, np.full(corners.shape[:-1] + (1,), self.height)], axis=-1)

    def residuals(self, rotation, translation, poses):
        reference = (self.project(rotation, translation, self.reference_points) - self.reference_pixels).reshape(-1)
        squares = (self.project(rotation, translation, self.on_plane(poses)) - self.squares).reshape(len(poses), 8)
        return reference, squares

    def initial_poses(self, rotation, translation):
        """Each sighting's (x, y, yaw) from its corners back-projected through the camera."""
        model = CameraModel(self.matrix, rotation, translation, (1, 1), self.height)
        plane = model.arena_from_pixels(self.squares)
        edge = (plane[:, 1] - plane[:, 0]) + (plane[:, 2] - plane[:, 3])
        return np.column_stack([plane.mean(axis=1), np.arctan2(edge[:, 1], edge[:, 0])])

    def solve(self, rotation, translation, poses, iterations=ITERATIONS):
        """Gauss–Newton from (rotation, translation, poses); (rotation, translation, poses, cost,
        covariance of the camera's 6 parameters per unit corner variance)."""
        step_c, step_s = 1e-7, 1e-7
        covariance = None
        for _ in range(iterations):
            r_ref, r_sq = self.residuals(rotation, translation, poses)
            # Camera Jacobians: 3 rotation (left, in the camera frame) and 3 translation parameters.
            jc_ref, jc_sq = np.empty((len(r_ref), 6)), np.empty(r_sq.shape + (6,))
            for k in range(6):
                delta = np.zeros(6)
                delta[k] = step_c
                rot = _small_rotation(delta[:3]) @ rotation
                ref, sq = self.residuals(rot, _small_rotation(delta[:3]) @ translation + delta[3:], poses)
                jc_ref[:, k], jc_sq[..., k] = (ref - r_ref) / step_c, (sq - r_sq) / step_c
            js = np.empty(r_sq.shape + (3,))
            for k in range(3):
                moved = poses.copy()
                moved[:, k] += step_s
                js[..., k] = (self.residuals(rotation, translation, moved)[1] - r_sq) / step_s
            A = jc_ref.T @ jc_ref + np.einsum('sik,sil->kl', jc_sq, jc_sq)
            b = jc_ref.T @ r_ref + np.einsum('sik,si->k', jc_sq, r_sq)
            B = np.einsum('sik,sil->skl', jc_sq, js)
            C = np.einsum('sik,sil->skl', js, js) + np.eye(3) * 1e-12
            bs = np.einsum('sik,si->sk', js, r_sq)
            C_inv = np.linalg.inv(C)
            BC = np.einsum('skl,slm->skm', B, C_inv)
            reduced = A - np.einsum('skm,snm->kn', BC, B)
            rhs = -b + np.einsum('skm,sm->k', BC, bs)
            delta_c = np.linalg.solve(reduced, rhs)
            delta_s = -np.einsum('skl,sl->sk', C_inv, bs + np.einsum('skl,k->sl', B, delta_c))
            turn = _small_rotation(delta_c[:3])
            rotation, translation = turn @ rotation, turn @ translation + delta_c[3:]
            poses = poses + delta_s
            covariance = np.linalg.inv(reduced)
            if np.abs(delta_c[:3]).max() < 1e-10 and np.abs(delta_c[3:]).max() < 1e-9:
                break
        r_ref, r_sq = self.residuals(rotation, translation, poses)
        return rotation, translation, poses, float(r_ref @ r_ref + np.sum(r_sq * r_sq)), covariance


def _view_error(model, covariance, grid=9):
    """Largest 1-σ plane position error (m) over a grid of the image, for camera parameter
    covariance `covariance` (6 × 6: rotation, translation as in _Problem.solve)."""
    width, height = model.size
    pixels = np.array([[u, v] for u in np.linspace(0, width - 1, grid) for v in np.linspace(0, height - 1, grid)])
    base = model.arena_from_pixels(pixels).reshape(-1)
    jacobian = np.empty((len(base), 6))
    for k in range(6):
        delta = np.zeros(6)
        delta[k] = 1e-7
        turn = _small_rotation(delta[:3])
        moved = CameraModel(model.matrix, turn @ model.rotation, turn @ model.translation + delta[3:], model.size,
                            model.tag_height)
        jacobian[:, k] = (moved.arena_from_pixels(pixels).reshape(-1) - base) / 1e-7
    per_point = np.einsum('ik,kl,il->i', jacobian, covariance, jacobian).reshape(-1, 2).sum(axis=1)
    return float(np.sqrt(per_point.max()))


def coverage(squares, size, grid=GRID):
    """Which cells of a grid over the image (grid[1] × grid[0] bools) hold a sighting's centre."""
    cells = np.zeros((grid[1], grid[0]), bool)
    if len(squares):
        centres = np.asarray(squares).mean(axis=1)
        col = np.clip((centres[:, 0] / size[0] * grid[0]).astype(int), 0, grid[0] - 1)
        row = np.clip((centres[:, 1] / size[1] * grid[1]).astype(int), 0, grid[1] - 1)
        cells[row, col] = True
    return cells


def fit_camera_pose(matrix, size, tag_height, reference_points, reference_pixels, squares, square_side):
    """PoseFit of a camera with rectified pinhole `matrix` (3 × 3) and images of `size`, from the
    board's corners (reference_points (M, 3) in the arena frame, seen at reference_pixels (M, 2)) and
    sightings of markers of side `square_side` m on the plane z = tag_height (squares (S, 4, 2), corner
    pixels in OpenCV's order); None if PnP finds no pose for the board."""
    matrix = np.asarray(matrix, np.float64)
    reference_points = np.asarray(reference_points, np.float64).reshape(-1, 3)
    reference_pixels = np.asarray(reference_pixels, np.float64).reshape(-1, 2)
    squares = np.asarray(squares, np.float64).reshape(-1, 4, 2)
    local = marker_corners_local(square_side)
    # IPPE wants the plane at z = 0: solved there, then lifted to the board's height.
    board_height = reference_points[0, 2]
    flat = reference_points - (0.0, 0.0, board_height)
    ok, rvecs, tvecs, _ = cv2.solvePnPGeneric(flat, reference_pixels, matrix, None, flags=cv2.SOLVEPNP_IPPE)
    if not ok or not len(rvecs):
        return None
    problem = _Problem(matrix, tag_height, reference_points, reference_pixels, squares, local)
    best = None
    for rvec, tvec in zip(rvecs, tvecs):
        rotation = _small_rotation(rvec)
        translation = np.asarray(tvec, np.float64).reshape(3) - rotation @ (0.0, 0.0, board_height)
        solved = problem.solve(rotation, translation, problem.initial_poses(rotation, translation))
        if np.all(np.isfinite(solved[3])) and (best is None or solved[3] < best[3]):
            best = solved
    rotation, translation, poses, _, _ = best
    # Drop the sightings that do not fit (misreads, half-hidden markers), then solve again.
    sq_rms = np.sqrt(np.mean(np.square(problem.residuals(rotation, translation, poses)[1]), axis=1))
    keep = ~((sq_rms > OUTLIER_PX) & (sq_rms > OUTLIER_FACTOR * np.median(sq_rms))) if len(sq_rms) else sq_rms > 0
    problem.squares = squares[keep]
    rotation, translation, poses, cost, covariance = problem.solve(rotation, translation, poses[keep])
    r_ref, r_sq = problem.residuals(rotation, translation, poses)
    model = CameraModel(matrix, rotation, translation, size, tag_height)
    dof = max(len(r_ref) + r_sq.size - 6 - poses.size, 1)
    variance = cost / dof
    on_plane = model.arena_from_pixels(reference_pixels, board_height)
    reference_mm = 1e3 * math.sqrt(np.mean(np.sum(np.square(on_plane - reference_points[:, :2]), axis=1)))
    return PoseFit(model, math.sqrt(np.mean(r_ref ** 2) * 2), math.sqrt(np.mean(r_sq ** 2) * 2) if r_sq.size else 0.0,
                   reference_mm, 1e3 * _view_error(model, covariance * variance), int(keep.sum()), int((~keep).sum()))
