"""The checkerboard scenario: every pose wholly in its camera's raw image, and the board as drawn is
where the lens puts it: OpenCV's own calibration from the drawn images finds the simulator's lens."""
import cv2
import numpy as np
import pytest

from tycho_sim import checkerboard
from tycho_sim.arena import Arena, load_layout


def test_poses_stay_inside_the_raw_image_and_vary():
    camera = load_layout()[1][2]
    poses = checkerboard.camera_poses(camera, seed=3)
    assert len(poses) == checkerboard.POSES_PER_CAMERA
    sizes = []
    for rotation, translation in poses:
        pixels, depths = checkerboard.project_board(camera, rotation, translation, checkerboard.board_outline())
        assert np.all(depths > 0) and pixels.min() >= 0 and np.all(pixels < (camera.width, camera.height))
        sizes.append(cv2.contourArea(pixels.astype(np.float32)) / (camera.width * camera.height))
    tilts = [np.degrees(np.arccos(abs(r[2, 2]))) for r, _ in poses]
    assert max(sizes) > 0.3 and min(sizes) < 0.1 and max(tilts) > 30


def test_an_unknown_camera_is_refused():
    with pytest.raises(ValueError, match='camera_9'):
        Arena(scenario='checkerboard', checkerboard_camera='camera_9')


def test_opencv_calibrates_the_drawn_board_to_the_simulated_lens():
    arena = Arena(scenario='checkerboard', seed=1, checkerboard_camera='camera_1')
    camera, renderer = arena.cameras[1], arena.renderers[1]
    columns, rows = checkerboard.INNER_CORNERS
    board = np.zeros((columns * rows, 3), np.float32)
    board[:, :2] = np.mgrid[0:columns, 0:rows].T.reshape(-1, 2) * checkerboard.SQUARE
    views, corners = [], []
    for k in range(0, checkerboard.POSES_PER_CAMERA, 2):
        arena.scene.time = (k + 0.5) * checkerboard.HOLD
        grey = cv2.cvtColor(renderer.render(arena.scene, k), cv2.COLOR_BayerBG2GRAY)
        found, points = cv2.findChessboardCorners(grey, (columns, rows))
        if found:
            criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 0.01)
            corners.append(cv2.cornerSubPix(grey, points, (5, 5), (-1, -1), criteria))
            views.append(board)
    assert len(views) >= 20
    rms, K, D, _, _ = cv2.calibrateCamera(views, corners, (camera.width, camera.height), None, None)
    true_K = camera.lens.K
    assert rms < 0.3
    assert np.all(np.abs(np.diag(K)[:2] / np.diag(true_K)[:2] - 1) < 0.002)
    assert np.all(np.abs(K[:2, 2] - true_K[:2, 2]) < 1.5)
    assert abs(D.ravel()[0] - camera.lens.D[0]) < 0.01
