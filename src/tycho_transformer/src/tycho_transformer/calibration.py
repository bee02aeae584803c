"""Transformer calibration maths: the board seen by a camera → x_offset, y_offset, angular_offset,
scale_factor (the original's method, with its weaknesses fixed).

Per qualifying frame (all nine board tags present, each once; other tags may be in view), the nine
tag centres in the x-negated image frame q_k are fitted to the ideal board p_k by a least-squares
similarity q ≈ t + (1 / scale) · R(angle) · p: offsets = t (the board centre from all nine tags), an
angle that works for any camera rotation, scale = metres per pixel. Frames are then averaged (the
angle on the circle) and the fit residual is the RMS distance, over every frame and tag, between the
observed centres mapped to the arena and the ideal board.
"""
import math
import os
import time

import numpy as np
import yaml

from tycho_common.checks import Problem
from tycho_common.paths import package_dir
from tycho_common.board import CALIBRATION_TAG_IDS, GRID_DIM, board_tag_positions
from tycho_transformer.transform import Calibration, arena_from_pixels


def calibration_file(namespace, directory=None):
    """Path of the calibration of the camera in `namespace` (e.g. /camera_0):
    <directory>/<ns>_transformer.yaml, by default in tycho_transformer/config."""
    if directory is None:
        directory = os.path.join(package_dir('tycho_transformer', __file__), 'config')
    name = namespace.strip('/').replace('/', '_') or 'camera'
    return os.path.join(directory, '%s_transformer.yaml' % name)


def board_centres(frame):
    """({tag id: centre (x', y') in the x-negated image frame}, missing ids) of the board's tags."""
    ids = frame.ids.tolist()
    centres, missing = {}, []
    for tag_id in CALIBRATION_TAG_IDS:
        if ids.count(tag_id) != 1:
            missing.append(tag_id)
            continue
        centre = frame.corners[ids.index(tag_id)].mean(axis=0)
        centres[tag_id] = np.array([-centre[0], centre[1]])
    return centres, missing


def fit_board(centres, grid_dim=GRID_DIM):
    """Calibration of one view of the board ({tag id: x-negated centre}); non-finite values for a
    degenerate view (all centres at one point)."""
    ideal = board_tag_positions(grid_dim)
    p = np.array([ideal[i] for i in CALIBRATION_TAG_IDS])
    q = np.array([centres[i] for i in CALIBRATION_TAG_IDS])
    p_mean, q_mean = p.mean(axis=0), q.mean(axis=0)
    pc, qc = p - p_mean, q - q_mean
    angle = math.atan2(np.sum(pc[:, 0] * qc[:, 1] - pc[:, 1] * qc[:, 0]), np.sum(pc * qc))
    c, s = math.cos(angle), math.sin(angle)
    rotated = pc @ np.array([[c, -s], [s, c]]).T
    pixels_per_metre = np.sum(qc * rotated) / np.sum(pc * pc)
    offset = q_mean - pixels_per_metre * (np.array([[c, -s], [s, c]]) @ p_mean)
    with np.errstate(divide='ignore'):
        scale = float(np.float64(1.0) / pixels_per_metre)
    return Calibration(float(offset[0]), float(offset[1]), angle, scale)


MIN_BOARD_PIXELS = 20.0   # px: the narrowest the board's 2 × grid_dim may look (1 m/px would be absurd)


def fit_problem(calibration, residual_m, max_residual_m, grid_dim=GRID_DIM):
    """Problem of a fit that is not finite, degenerate (the board smaller than MIN_BOARD_PIXELS, or
    mirrored), or whose residual (m) is not below `max_residual_m`; None for a usable one."""
    if not all(math.isfinite(v) for v in calibration) or not math.isfinite(residual_m):
        return Problem('calibration not finite', 'the fit is not finite (%s, residual %s): the board\'s tags '
                       'are not where a board can be' % (calibration_summary(calibration), residual_m))
    if not 0 < calibration.scale_factor <= 2 * grid_dim / MIN_BOARD_PIXELS:
        return Problem('calibration degenerate', 'the fit is degenerate (%s): the board spans %.1f px, at least '
                       '%g expected' % (calibration_summary(calibration), 2 * grid_dim / calibration.scale_factor
                                        if calibration.scale_factor else 0.0, MIN_BOARD_PIXELS))
    if not residual_m <= max_residual_m:
        return Problem('calibration residual', 'fit residual %.2f mm exceeds max_residual_mm %.2f (%s). Check that '
                       'the board is flat, fully in view and built with grid_dim %.3f m'
                       % (residual_m * 1e3, max_residual_m * 1e3, calibration_summary(calibration), grid_dim))
    return None


def calibration_summary(calibration):
    return ('x_offset %.3f px, y_offset %.3f px, angular_offset %.6f rad (%.3f deg), scale_factor %.6e m/px'
            % (calibration.x_offset, calibration.y_offset, calibration.angular_offset,
               math.degrees(calibration.angular_offset), calibration.scale_factor))


def average(calibrations):
    """Mean of several calibrations, the angle averaged on the circle."""
    angles = np.array([cal.angular_offset for cal in calibrations])
    return Calibration(float(np.mean([cal.x_offset for cal in calibrations])),
                       float(np.mean([cal.y_offset for cal in calibrations])),
                       math.atan2(np.mean(np.sin(angles)), np.mean(np.cos(angles))),
                       float(np.mean([cal.scale_factor for cal in calibrations])))


def residual(calibration, views, grid_dim=GRID_DIM):
    """RMS distance (m) between the views' tag centres mapped to the arena and the ideal board."""
    ideal = board_tag_positions(grid_dim)
    errors = []
    for centres in views:
        for tag_id, flipped in centres.items():
            # Back to image pixels (un-negate x) and through the transformer's own formula.
            arena = arena_from_pixels([-flipped[0], flipped[1]], calibration)
            errors.append(np.hypot(*(arena - ideal[tag_id])))
    return float(np.sqrt(np.mean(np.square(errors))))


class BoardCalibration(object):
    """Collects views of the board until `frames` usable ones are in, then gives the averaged
    calibration. A view whose own fit is not usable (fit_problem) is refused, so that one bad frame
    cannot spoil the average."""

    def __init__(self, frames=30, grid_dim=GRID_DIM, max_residual_m=0.005):
        self.frames, self.grid_dim, self.max_residual_m = frames, grid_dim, max_residual_m
        self.views = []

    def add(self, frame):
        """(board tag IDs the frame lacks, Problem of a refused view or None); the frame's view of the
        board is kept when it shows all nine tags, each once, and fits."""
        centres, missing = board_centres(frame)
        if missing or self.complete:
            return missing, None
        fit = fit_board(centres, self.grid_dim)
        with np.errstate(all='ignore'):
            problem = fit_problem(fit, residual(fit, [centres], self.grid_dim), self.max_residual_m, self.grid_dim)
        if problem is None:
            self.views.append(centres)
        return [], problem

    @property
    def complete(self):
        return len(self.views) >= self.frames

    def result(self):
        """(Calibration, residual in metres, Problem or None) of the views collected: the Problem
        says why the result must not be written."""
        calibration = average([fit_board(view, self.grid_dim) for view in self.views])
        with np.errstate(all='ignore'):
            residual_m = residual(calibration, self.views, self.grid_dim)
        return calibration, residual_m, fit_problem(calibration, residual_m, self.max_residual_m, self.grid_dim)


def calibration_yaml(calibration, residual_m, frames):
    """The calibration file's text: the four keys the transformer reads, and a comment."""
    header = ('# Tycho transformer calibration, %s: %d frames of the board, fit residual %.2f mm.\n'
              '# Written by tycho_transformer calibrator (roslaunch tycho_launchers transformer_calibration.launch).\n'
              % (time.strftime('%Y-%m-%d %H:%M:%S'), frames, residual_m * 1e3))
    # PyYAML writes floats so that YAML 1.1 (rosparam) reads them back as floats, e.g. 1.0e-05.
    return header + yaml.safe_dump(dict(calibration._asdict()), default_flow_style=False, sort_keys=False)
