"""Recalibrating a camera from the robots, without the board: while the robots move, the tags that the
other cameras place in the arena are ground control points for the camera's pose. Each of the camera's
markers (its centre, in pixels of the rectified image) is paired with the other cameras' poses of that
tag at the same time (interpolated between their frames around it; where several see it, their mean
weighted by the variance each states, which holds its calibration's uncertainty in its view too),
and the camera's pose is fitted to those pairs by the board calibration's estimator
(tycho_transformer.pose_fit), the points lying on the tag plane.

The fit is refused, naming the reason, when the pairs cannot fix the pose: too few tags or points,
points in one part of the image only, or a residual that says the other cameras disagree with each
other (or the robots moved too fast for the interpolation).
"""
import collections
import math

import numpy as np

from tycho_common.interpolation import tags_at
from tycho_transformer.calibration import fit_similarity
from tycho_transformer.pose_fit import GRID, coverage, fit_camera_pose

OUTLIER_PX = 3.0        # a pair this many RMS residuals off the first fit is left out of the second

RecalibrationSettings = collections.namedtuple('RecalibrationSettings', 'min_tags min_points min_cells max_residual_mm')
RECALIBRATION_DEFAULTS = RecalibrationSettings(min_tags=8, min_points=300, min_cells=8, max_residual_mm=1.5)
#: Ground control points: arena (x, y) of tag centres (n, 2) from the other cameras, the camera's
#: pixels of them (n, 2), and the tag IDs (n,).
ControlPoints = collections.namedtuple('ControlPoints', 'points pixels ids')


class RecalibrationError(ValueError):
    """Why a camera cannot be recalibrated from what was collected (the message names the fix)."""


def control_points(own, others):
    """ControlPoints from the camera's frames `own` [(stamp, {id: centre (u, v) px})] and the other
    cameras' {camera: [(stamp, {id: (x, y, position variance m²)})]} (each sorted by stamp)."""
    points, pixels, ids = [], [], []
    for stamp, centres in own:
        seen = [tags_at(stamp, frames) or {} for frames in others.values()]
        for j, pixel in centres.items():
            places = np.array([s[j] for s in seen if j in s], float).reshape(-1, 3)
            if len(places) and all(map(math.isfinite, pixel)) and np.isfinite(places).all() \
                    and (places[:, 2] > 0).all():
                weights = 1.0 / places[:, 2]
                points.append(weights @ places[:, :2] / weights.sum())
                pixels.append(pixel)
                ids.append(j)
    return ControlPoints(np.array(points, float).reshape(-1, 2), np.array(pixels, float).reshape(-1, 2),
                         np.array(ids, int))


def recalibrate(matrix, size, tag_height, gcps, settings=RECALIBRATION_DEFAULTS, what='the camera', centre_height=None):
    """(PoseFit, the original's similarity fitted to the same points, the points used) of a camera
    with rectified pinhole `matrix` and images of `size`, from ControlPoints on the tag plane, its
    optical centre held at `centre_height` (m) if given; RecalibrationError saying what is missing.
    Why hold it: a scale error of the cameras that place the points (their own heights' errors) moves
    this camera's fitted height by as much, and nothing in the points tells the two apart; a bump turns
    and shifts a camera, its height is what the board calibration found."""
    tags, count = len(set(gcps.ids.tolist())), len(gcps.points)
    if count == 0:
        raise RecalibrationError('%s: no tag it saw was seen by another camera at the same time: it overlaps no '
                                 'other camera (or none is running); recalibrate it with the board '
                                 '(transformer_calibration.launch)' % what)
    if tags < settings.min_tags or count < settings.min_points:
        raise RecalibrationError('%s: %d poses of %d tags seen by another camera too, of %d poses of %d tags needed; '
                                 'collect for longer, with more robots moving in its overlaps' % (
                                     what, count, tags, settings.min_points, settings.min_tags))
    cells = int(coverage(gcps.pixels, size).sum())
    if cells < settings.min_cells:
        raise RecalibrationError('%s: the tags seen by another camera too cover %d of the %d × %d cells of its '
                                 'image, %d needed: they fix its pose in one part of the view only; let the robots '
                                 'cover its overlaps with the other cameras' % (what, cells, GRID[0], GRID[1],
                                                                               settings.min_cells))
    keep = np.ones(count, bool)
    for _ in range(2):
        fit = _fit(matrix, size, tag_height, gcps.points[keep], gcps.pixels[keep], centre_height)
        if fit is None:
            raise RecalibrationError('%s: no camera pose fits the tags seen by another camera too' % what)
        off = np.hypot(*(fit.model.project(_on_plane(gcps.points, tag_height)) - gcps.pixels).T)
        keep = off <= OUTLIER_PX * max(fit.reference_px, 0.05)
    if fit.reference_mm > settings.max_residual_mm:
        raise RecalibrationError('%s: fitted with a residual of %.2f mm RMS (at most %.2f): the other cameras '
                                 'disagree with each other where it overlaps them, or the robots moved too fast; '
                                 'check their consistency on /diagnostics' % (what, fit.reference_mm,
                                                                              settings.max_residual_mm))
    pixels = gcps.pixels[keep]
    similarity = fit_similarity(gcps.points[keep], np.stack([-pixels[:, 0], pixels[:, 1]], axis=1))
    return fit, similarity, int(keep.sum())


def _on_plane(points, height):
    return np.concatenate([points, np.full((len(points), 1), height)], axis=1)


def _fit(matrix, size, tag_height, points, pixels, centre_height):
    return fit_camera_pose(matrix, size, tag_height, tag_height, _on_plane(points, tag_height), pixels,
                           np.zeros((0, 1, 2)), np.zeros((1, 2)), centre_height)
