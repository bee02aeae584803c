"""The transformer's computation: the original's worked example (its README), and message validation."""
import math

import numpy as np
import pytest

from tycho_common.positions import decode_positions
from tycho_transformer.transform import (CORNER_SIGMA, NOISE_FLOOR, NOISE_SECONDS, WHOLE_PIXEL_VARIANCE, Calibration,
                                         CalibrationError, CameraGeometry, CornerNoise, arena_from_pixels,
                                         calibration_from_values, corner_variances, frame_poses,
                                         measurement_covariance, tag_poses)

EXAMPLE = Calibration(x_offset=-800.0, y_offset=600.0, angular_offset=0.1, scale_factor=0.002)
EXAMPLE_MESSAGE = [5, 6, 7, 810, 590, 830, 591, 830, 611, 809, 610]
IMAGE = (1620, 1220)


def test_worked_example_corners():
    frame = decode_positions(EXAMPLE_MESSAGE)
    arena = arena_from_pixels(frame.corners[0], EXAMPLE)
    assert np.allclose(arena[:, 0], [-0.021897, -0.061497, -0.057504, -0.015913], atol=1e-6)
    assert np.allclose(arena[:, 1], [-0.017903, -0.011920, 0.027880, 0.021697], atol=1e-6)


def test_worked_example_pose():
    (pose,), problems = frame_poses(decode_positions(EXAMPLE_MESSAGE), EXAMPLE, 50, IMAGE)
    assert problems == []
    assert pose.tag_id == 7
    assert (pose.x, pose.y) == pytest.approx((-0.039203, 0.004938), abs=1e-6)
    assert pose.yaw == pytest.approx(2.991634, abs=1e-6)
    assert (math.sin(pose.yaw / 2), math.cos(pose.yaw / 2)) == pytest.approx((0.997190, 0.074909), abs=1e-6)


def test_square_fit_yaw_agrees_on_a_perfect_square_and_halves_the_noise():
    rng = np.random.default_rng(0)
    cal = Calibration(-810.0, 610.0, 2.4, 0.0025)
    yaws = rng.uniform(-math.pi, math.pi, 2000)
    square = np.array([[-8.0, -8.0], [8.0, -8.0], [8.0, 8.0], [-8.0, 8.0]])   # TL TR BR BL in pixels
    errors = {'top_edge': [], 'square_fit': []}
    for yaw in yaws:
        c, s = math.cos(yaw), math.sin(yaw)
        corners = square @ np.array([[c, -s], [s, c]]).T + (900.0, 500.0)
        exact = {k: tag_poses([1], corners[None], cal, k)[0].yaw for k in errors}
        assert exact['square_fit'] == pytest.approx(exact['top_edge'], abs=1e-9)
        rounded = np.rint(corners + rng.uniform(-0.5, 0.5, 2))
        for k in errors:
            errors[k].append(abs(math.remainder(tag_poses([1], rounded[None], cal, k)[0].yaw - exact[k], 2 * math.pi)))
    assert np.std(errors['square_fit']) < 0.65 * np.std(errors['top_edge'])


def test_unknown_ids_and_duplicates_are_reported_and_dropped():
    data = [1, 2] + [7, 810, 590, 830, 591, 830, 611, 809, 610] + [60, 30, 30, 40, 30, 40, 40, 30, 40] + \
           [7, 10, 10, 20, 10, 20, 20, 10, 20] + [9, 10, 10, 20, 10, 20, 20, 10, 20]
    poses, problems = frame_poses(decode_positions(data), EXAMPLE, 50, IMAGE)
    assert [p.tag_id for p in poses] == [9]
    assert poses[0].x == pytest.approx(tag_poses([9], np.array([[[10, 10], [20, 10], [20, 20], [10, 20]]]), EXAMPLE)[0].x)
    assert any('60' in p.text and 'outside' in p.text for p in problems)
    assert any('tag ID 7 detected 2 times' in p.text for p in problems)


def test_markers_outside_the_image_at_its_edge_or_not_squares_are_dropped():
    good = [10, 10, 20, 10, 20, 20, 10, 20]
    markers = {1: good, 2: [1610, 10, 1625, 10, 1625, 20, 1610, 20],          # a corner beyond the width
               3: [10, 1210, 20, 1210, 20, 1221, 10, 1221],                    # beyond the height
               4: [10, 10, 10, 20, 20, 20, 20, 10],                            # turning the wrong way
               5: [10, 10, 20, 10, 30, 10, 40, 10],                            # collinear
               6: [10, 10, 12, 10, 12, 12, 10, 12],                            # 4 px²
               7: [10, 10, 20, 10, 12, 12, 10, 20],                            # not convex
               8: [400, 300, 1200, 300, 1200, 900, 400, 900],                  # a large square
               9: [100, 1199, 120, 1199, 120, 1219, 100, 1219],                # 1 px from the edge: cut off?
               10: [100, 1195, 120, 1195, 120, 1215, 100, 1215],               # 5 px: its margin is in view
               11: [0, 0, 1620, 0, 1620, 1220, 0, 1220]}                       # the whole image
    data = [1, 2] + [v for tag, corners in markers.items() for v in [tag] + corners]
    poses, problems = frame_poses(decode_positions(data), EXAMPLE, 50, IMAGE)
    assert [p.tag_id for p in poses] == [1, 8, 10]
    kinds = sorted(p.kind for p in problems)
    assert kinds == ['corners at the image edge'] * 4 + ['degenerate marker'] * 4
    assert any('tag 2: a corner outside the 1620 x 1220 image' in p.text for p in problems)
    assert any('tag 9: a corner outside the 1620 x 1220 image or within 4.0 px of its edge' in p.text
               for p in problems)


def test_calibration_values_are_checked():
    good = EXAMPLE._asdict()
    assert calibration_from_values(good, 'f.yaml') == EXAMPLE
    with pytest.raises(CalibrationError, match=r'scale_factor missing in f.yaml.*transformer_calibration.launch'):
        calibration_from_values(dict(good, scale_factor=None), 'f.yaml')
    with pytest.raises(CalibrationError, match='not a number'):
        calibration_from_values(dict(good, x_offset='1e-05'), 'f.yaml')
    with pytest.raises(CalibrationError, match='> 0'):
        calibration_from_values(dict(good, scale_factor=0.0), 'f.yaml')


def squares(rng, count, side=(15.0, 25.0)):
    """`count` markers' corners (count, 4, 2): squares of random side, turn, place and corner order."""
    unit = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])
    out = []
    for _ in range(count):
        yaw, size = rng.uniform(-math.pi, math.pi), rng.uniform(*side)
        c, s = math.cos(yaw), math.sin(yaw)
        corners = size * unit @ np.array([[c, -s], [s, c]]).T + rng.uniform(100, 1500, 2)
        out.append(corners[::-1] if rng.random() < 0.5 else corners)      # either turning order
    return np.array(out)


def test_corner_variances_measure_the_corners_spread_about_a_square():
    rng = np.random.default_rng(3)
    perfect = squares(rng, 200)
    assert np.allclose(corner_variances(perfect), 0.0, atol=1e-9)
    for sigma in (0.1, 0.3, 1.0):
        noisy = perfect + rng.normal(0.0, sigma, perfect.shape)
        assert np.mean(corner_variances(noisy)) == pytest.approx(sigma ** 2, rel=0.1)
    sheared = perfect.copy()
    sheared[:, 0] += (3.0, 0.0)      # one corner 3 px off: the fit takes a quarter each into place and size
    assert np.allclose(corner_variances(sheared), 9.0 / 2 / 4, rtol=1e-9)
    assert corner_variances(np.zeros((0, 4, 2))).shape == (0,)


def test_corner_noise_is_measured_over_the_last_second_of_frames_or_fixed():
    rng = np.random.default_rng(4)
    measured = CornerNoise()
    assert measured.sigma == pytest.approx(CORNER_SIGMA)

    def frames(noise, sigma, start, count, markers=10):
        for k in range(count):
            corners = squares(rng, markers)
            noise.add(start + k / 15.0, corners + rng.normal(0.0, sigma, corners.shape))
    frames(measured, 0.3, 100.0, 30)
    assert measured.sigma == pytest.approx(0.3, rel=0.1)
    assert len(measured.frames) == 15 and measured.frames[0][0] > measured.frames[-1][0] - NOISE_SECONDS
    frames(measured, 0.1, 102.0, 15)             # a second later, only the new frames count
    assert measured.sigma == pytest.approx(0.1, rel=0.1)
    wild = squares(rng, 3)
    wild[:, 0] += (50.0, 0.0)                      # bad quads, not noise: the median does not move
    measured.add(103.0, wild)
    assert measured.sigma == pytest.approx(0.1, rel=0.12)
    measured.add(103.1, np.zeros((0, 4, 2)))       # a frame without markers
    frames(measured, 0.2, 10.0, 2)                 # the clock went back (a bag played again): starts over
    assert len(measured.frames) == 2 and measured.frames[0][0] == 10.0
    # It states what the last second of frames shows, whatever came before: a run transformed again from
    # a later start states the same once a second of its frames has passed.
    recorded = [(20.0 + k / 15.0, squares(rng, 6) + rng.normal(0.0, 0.2, (6, 4, 2))) for k in range(45)]
    live, again = CornerNoise(), CornerNoise()
    for stamp, corners in recorded:
        live.add(stamp, corners)
    for stamp, corners in recorded[20:]:
        again.add(stamp, corners)
    assert again.variance == live.variance
    clean = CornerNoise(subpixel=False)
    frames(clean, 0.0, 0.0, 5)
    assert clean.sigma == pytest.approx(NOISE_FLOOR)             # noiseless corners never claim less
    fixed = CornerNoise(0.2, subpixel=False)
    frames(fixed, 2.0, 0.0, 5)
    assert fixed.variance == pytest.approx(0.2 ** 2 + WHOLE_PIXEL_VARIANCE)
    assert CornerNoise.from_params({'corner_sigma': 0.0, 'subpixel_corners': True}).fixed is False
    assert CornerNoise.from_params({'corner_sigma': 0.2, 'subpixel_corners': True}).sigma == pytest.approx(0.2)


def test_a_camera_geometry_states_the_covariance_of_its_corner_noise():
    geometry = CameraGeometry(EXAMPLE, 'similarity', 0.04, 'square_fit')
    for sigma in (0.05, 0.15, 0.4):
        planar, full = geometry.covariances(sigma)
        assert planar == pytest.approx(measurement_covariance(EXAMPLE, 0.04, 'square_fit', sigma), rel=1e-12)
        assert (full[0], full[7], full[35]) == pytest.approx((planar[0], planar[4], planar[8]), rel=1e-12)
    assert geometry.covariances(0.3)[0][8] == pytest.approx(4 * geometry.covariances(0.15)[0][8])
