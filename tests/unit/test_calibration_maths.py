"""Transformer calibration maths on a synthetic board, at camera rotations across the full circle."""
import math

import numpy as np
import pytest
import yaml

from tycho_common.positions import PositionsFrame
from tycho_common.board import board_tag_positions
from tycho_transformer.calibration import (BoardCalibration, board_centres, calibration_file,
                                           calibration_yaml, fit_board, fit_problem)
from tycho_transformer.transform import Calibration, arena_from_pixels


def synthetic_frame(truth, noise=0.0, rng=None, extra_ids=()):
    """A positions frame of the board as a camera with calibration `truth` sees it (corners exact)."""
    c, s = math.cos(truth.angular_offset), math.sin(truth.angular_offset)
    half = 0.02
    ids, corners = [], []
    positions = dict(board_tag_positions())
    positions.update({i: (0.5 + 0.1 * k, -0.3) for k, i in enumerate(extra_ids)})
    for tag_id, (x, y) in positions.items():
        tag = []
        for dx, dy in ((-half, half), (half, half), (half, -half), (-half, -half)):
            # Inverse of the transformer: (−u, v) = offset + (1 / scale) · R(angle) · arena.
            ax, ay = x + dx, y + dy
            flipped_u = truth.x_offset + (c * ax - s * ay) / truth.scale_factor
            v = truth.y_offset + (s * ax + c * ay) / truth.scale_factor
            tag.append([-flipped_u, v])
        ids.append(tag_id)
        corners.append(tag)
    corners = np.array(corners)
    if noise:
        corners = corners + rng.normal(0, noise, corners.shape)
    return PositionsFrame(1, 0, np.array(ids), corners)


@pytest.mark.parametrize('degrees', list(range(-180, 181, 15)) + [-179.9, 0.8 * 180 / math.pi, 90.01])
def test_exact_board_recovers_the_calibration(degrees):
    truth = Calibration(-812.3, 604.1, math.radians(degrees), 0.00254)
    centres, missing = board_centres(synthetic_frame(truth))
    assert missing == []
    fitted = fit_board(centres)
    assert fitted.x_offset == pytest.approx(truth.x_offset, rel=1e-6)
    assert fitted.y_offset == pytest.approx(truth.y_offset, rel=1e-6)
    assert fitted.scale_factor == pytest.approx(truth.scale_factor, rel=1e-6)
    assert abs(math.remainder(fitted.angular_offset - truth.angular_offset, 2 * math.pi)) < 1e-6 * math.pi


def test_board_frame_maps_tags_to_their_ideal_positions():
    truth = Calibration(-700.0, 500.0, 2.9, 0.002)
    fitted = fit_board(board_centres(synthetic_frame(truth))[0])
    frame = synthetic_frame(truth)
    for tag_id, corners in zip(frame.ids, frame.corners):
        centre = arena_from_pixels(corners, fitted).mean(axis=0)
        assert np.allclose(centre, board_tag_positions()[tag_id], atol=1e-9)


def test_averaging_noisy_frames_and_residual():
    rng = np.random.default_rng(3)
    truth = Calibration(-810.0, 610.0, math.radians(179.5), 0.0025)   # the angle wraps between frames
    board = BoardCalibration(frames=30)
    for _ in range(40):
        board.add(synthetic_frame(truth, noise=0.3, rng=rng, extra_ids=(3, 4)))
    assert board.complete and len(board.views) == 30
    result, residual, pose, problem = board.result()
    assert problem is None
    assert abs(math.remainder(result.angular_offset - truth.angular_offset, 2 * math.pi)) < math.radians(0.05)
    assert result.scale_factor == pytest.approx(truth.scale_factor, rel=1e-3)
    # 0.3 px of corner noise, 0.15 px per centre, 2.5 mm/px: about 0.4 mm.
    assert 0.1e-3 < residual < 1.0e-3


def test_a_frame_without_the_whole_board_does_not_count():
    truth = Calibration(-810.0, 610.0, 0.3, 0.0025)
    frame = synthetic_frame(truth)
    keep = frame.ids != 23
    partial = frame._replace(ids=frame.ids[keep], corners=frame.corners[keep])
    board = BoardCalibration(frames=2)
    assert board.add(partial) == ([23], None)
    doubled = frame._replace(ids=np.append(frame.ids, 17), corners=np.vstack([frame.corners, frame.corners[:1]]))
    assert board.add(doubled) == ([17], None)
    assert board.views == []


def test_bad_views_are_refused_and_never_make_a_result():
    truth = Calibration(-810.0, 610.0, 0.3, 0.0025)
    frame = synthetic_frame(truth)
    moved = frame.corners.copy()
    moved[list(frame.ids).index(31)] += 8.0    # one tag 8 px (2 cm) off
    at_zero = np.zeros_like(frame.corners)     # every corner at pixel 0: the fit would be infinite
    tiny = (frame.corners - frame.corners.mean(axis=(0, 1))) * 0.01 + 500.0   # a board 1.2 px wide
    mirrored = frame.corners * [-1.0, 1.0] + [1620.0, 0.0]
    board = BoardCalibration(frames=1)
    expected = {'calibration residual': moved, 'calibration not finite': at_zero,
                'calibration degenerate': tiny}
    for kind, corners in expected.items():
        missing, problem = board.add(frame._replace(corners=corners))
        assert missing == [] and problem.kind == kind, kind
    assert board.add(frame._replace(corners=mirrored))[1] is not None
    assert board.views == [] and not board.complete
    assert board.add(frame) == ([], None) and board.complete
    assert board.result()[3] is None


def test_fit_problem_refuses_non_finite_and_nan_residuals():
    good = Calibration(-810.0, 610.0, 0.3, 0.0025)
    assert fit_problem(good, 0.001, 0.005) is None
    assert fit_problem(good, float('nan'), 0.005).kind == 'calibration not finite'
    assert fit_problem(good._replace(scale_factor=float('inf')), 0.0, 0.005).kind == 'calibration not finite'
    assert fit_problem(good._replace(scale_factor=-0.0025), 0.0, 0.005).kind == 'calibration degenerate'
    assert fit_problem(good, 0.006, 0.005).kind == 'calibration residual'


def test_yaml_reads_back_as_floats(tmp_path):
    cal = Calibration(-810.0, 610.0, 1e-5, 2.5e-3)
    text = calibration_yaml(cal, 0.0004, 30)
    values = yaml.safe_load(text)
    assert values == cal._asdict()
    assert all(isinstance(v, float) for v in values.values())


def test_file_name_follows_the_namespace(tmp_path):
    assert calibration_file('/camera_1/', str(tmp_path)) == str(tmp_path / 'camera_1_transformer.yaml')
    assert calibration_file('/camera_2').endswith('tycho_transformer/config/camera_2_transformer.yaml')
