"""Recalibrating a camera from the tags other cameras place (tycho_transformer.recalibration): the
pairing of its markers with the others' poses, the fitted pose, and the refusals."""
import math

import cv2
import numpy as np
import pytest

from tycho_common.camera_model import CameraModel
from tycho_common.interpolation import tags_at
from tycho_transformer.recalibration import (RECALIBRATION_DEFAULTS, ControlPoints, RecalibrationError, control_points,
                                             recalibrate)
from tycho_transformer.transform import arena_from_pixels

MATRIX = np.array([[1201.6, 0, 812.4], [0, 1201.6, 607.9], [0, 0, 1]])
SIZE = (1620, 1220)
TAG_HEIGHT = 0.14


def camera(centre=(0.75, 0.02, 2.52), tilt=(0.02, -0.015, 0.3)):
    """A camera looking down over `centre`, tilted by small rotations (rad) about x, y and turned about z."""
    down = np.diag([1.0, -1.0, -1.0])
    rotation = cv2.Rodrigues(np.array(tilt, float))[0] @ down
    return CameraModel(MATRIX, rotation, -rotation @ np.asarray(centre), SIZE, TAG_HEIGHT)


def gcps(model, count=1500, noise=0.3e-3, seed=0, where=None):
    """ControlPoints of tags spread over `model`'s view (or within `where` px of the image's top-left
    corner), the other cameras' poses off by `noise` (m)."""
    rng = np.random.default_rng(seed)
    limit = SIZE if where is None else (where, where)
    pixels = rng.uniform((20, 20), (limit[0] - 20, limit[1] - 20), size=(count, 2))
    points = model.arena_from_pixels(pixels) + rng.normal(0, noise, (count, 2))
    return ControlPoints(points, pixels, rng.integers(0, 20, count))


def test_the_pose_is_found_from_the_other_cameras_tags():
    truth = camera()
    points = gcps(truth)
    points.points[:15] += 0.03                        # a few misread tags, 3 cm off
    fit, similarity, used = recalibrate(MATRIX, SIZE, TAG_HEIGHT, points)
    assert np.linalg.norm(fit.model.centre - truth.centre) < 2e-3
    turn = cv2.Rodrigues(fit.model.rotation @ truth.rotation.T)[0]
    assert math.degrees(np.linalg.norm(turn)) < 0.02
    assert used <= len(points.points) - 15 and fit.reference_mm < 0.5
    # The original's similarity fits the same points to millimetres (exact only straight down; this one tilts 1.4°).
    assert np.percentile(np.hypot(*(arena_from_pixels(points.pixels, similarity) - points.points).T), 50) < 10e-3


def test_too_few_tags_or_points_one_corner_or_disagreeing_cameras_are_refused():
    truth = camera()
    with pytest.raises(RecalibrationError, match='overlaps no other camera'):
        recalibrate(MATRIX, SIZE, TAG_HEIGHT, ControlPoints(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0, int)))
    few = gcps(truth)
    few = few._replace(ids=few.ids % 3)
    with pytest.raises(RecalibrationError, match='1500 poses of 3 tags .* 300 poses of 8 tags needed'):
        recalibrate(MATRIX, SIZE, TAG_HEIGHT, few)
    with pytest.raises(RecalibrationError, match='cover 1 of the 4 × 3 cells .* 8 needed'):
        recalibrate(MATRIX, SIZE, TAG_HEIGHT, gcps(truth, where=350))
    with pytest.raises(RecalibrationError, match='residual of .* mm RMS'):
        recalibrate(MATRIX, SIZE, TAG_HEIGHT, gcps(truth, noise=4e-3))
    assert RECALIBRATION_DEFAULTS.min_tags == 8


def test_markers_are_paired_with_the_other_cameras_poses_at_their_time():
    # Tag 3 moves along x at 0.1 m/s; camera a sees it at t = 0 and 1/15 s, camera b at the same times
    # 1 mm off, camera c 30 ms later (interpolated), stating 4 times b's variance.
    def frames(offset, variance, shift=0.0):
        return [(t + shift, {3: (0.1 * (t + shift) + offset, 0.5, variance)}) for t in (0.0, 1 / 15.0, 2 / 15.0)]
    others = {'b': frames(0.001, 1e-6), 'c': frames(0.0, 4e-6, 0.03)}
    assert list(tags_at(0.05, others['c'])) == [3]
    assert tags_at(0.05, others['c'])[3] == pytest.approx((0.005, 0.5, 4e-6))
    assert tags_at(0.5, others['c']) is None and tags_at(0.0, others['c']) is None
    assert tags_at(0.03, others['c']) == others['c'][0][1]                       # a frame of that very stamp
    assert tags_at(0.05, [others['c'][0], others['c'][2]]) is None               # a frame lost in between
    own = [(1 / 15.0, {3: (100.0, 200.0), 9: (300.0, 400.0)}), (0.2, {3: (101.0, 200.0)})]
    found = control_points(own, others)
    assert found.ids.tolist() == [3]                  # tag 9: no other camera saw it; t = 0.2: past b's frames
    assert found.points[0] == pytest.approx((0.1 / 15.0 + 0.0008, 0.5))    # b weighs 4 times c
    others['c'][1][1][3] = (float('nan'), 0.5, 4e-6)
    assert control_points(own, others).ids.tolist() == []                   # a pose not finite: no point
    assert found.pixels.tolist() == [[100.0, 200.0]]


def test_the_cameras_scale_error_does_not_become_this_cameras_height_when_it_is_held():
    # The cameras that place the points see the arena 0.05 % too large about its origin (a camera 3 m
    # up with its height 1.5 mm off): fitted freely, this camera's height takes that on and its poses
    # the other cameras' error; held at its board height, it keeps its own scale.
    truth = camera()
    points = gcps(truth, noise=0.1e-3)
    points = points._replace(points=points.points * 1.0005)
    free, _, _ = recalibrate(MATRIX, SIZE, TAG_HEIGHT, points)
    held, _, _ = recalibrate(MATRIX, SIZE, TAG_HEIGHT, points, centre_height=truth.centre[2])
    assert held.model.centre[2] == pytest.approx(truth.centre[2], abs=1e-6)
    assert abs(free.model.centre[2] - truth.centre[2]) > 0.5e-3
    pixels = np.array([[u, v] for u in np.linspace(50, SIZE[0] - 50, 9) for v in np.linspace(50, SIZE[1] - 50, 7)])
    def worst(fit):
        return np.hypot(*(fit.model.arena_from_pixels(pixels) - truth.arena_from_pixels(pixels)).T).max()
    print('largest error in the view: free %.2f mm, held %.2f mm' % (worst(free) * 1e3, worst(held) * 1e3))
    assert worst(held) < 0.6 * worst(free)
