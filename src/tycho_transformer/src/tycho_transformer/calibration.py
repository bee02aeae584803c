"""Transformer calibration maths: the board seen by a camera → x_offset, y_offset, angular_offset,
scale_factor (spec §3.2, with its weaknesses fixed).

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

from tycho_common.paths import package_dir
from tycho_transformer.board import CALIBRATION_TAG_IDS, GRID_DIM, board_tag_positions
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
    """Calibration of one view of the board ({tag id: x-negated centre})."""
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
    return Calibration(float(offset[0]), float(offset[1]), angle, 1.0 / pixels_per_metre)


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
    """Collects views of the board until `frames` qualify, then gives the averaged calibration."""

    def __init__(self, frames=30, grid_dim=GRID_DIM):
        self.frames, self.grid_dim = frames, grid_dim
        self.views = []

    def add(self, frame):
        """Uses `frame` if it shows the whole board; returns the board tag IDs it lacks."""
        centres, missing = board_centres(frame)
        if not missing and len(self.views) < self.frames:
            self.views.append(centres)
        return missing

    @property
    def complete(self):
        return len(self.views) >= self.frames

    def result(self):
        """(Calibration, residual in metres) of the views collected."""
        calibration = average([fit_board(view, self.grid_dim) for view in self.views])
        return calibration, residual(calibration, self.views, self.grid_dim)


def calibration_yaml(calibration, residual_m, frames):
    """The calibration file's text: the four keys the transformer reads, and a comment."""
    header = ('# Tycho transformer calibration, %s: %d frames of the board, fit residual %.2f mm.\n'
              '# Written by tycho_transformer calibrator (roslaunch tycho_launchers transformer_calibration.launch).\n'
              % (time.strftime('%Y-%m-%d %H:%M:%S'), frames, residual_m * 1e3))
    # PyYAML writes floats so that YAML 1.1 (rosparam) reads them back as floats, e.g. 1.0e-05.
    return header + yaml.safe_dump(dict(calibration._asdict()), default_flow_style=False, sort_keys=False)
