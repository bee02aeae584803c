"""The camera model (projection, back-projection, its file keys) and the calibration of a camera's pose
from the board at the arena origin and laid down over the view, on tilted simulated cameras."""
import math

import cv2
import numpy as np
import pytest
import yaml

from tycho_common.board import CALIBRATION_TAG_IDS, board_tag_positions
from tycho_common.camera_model import CameraModel, CameraModelError, quaternion_of, rotation_of
from tycho_common.positions import PositionsFrame
from tycho_sim.arena import load_layout, transformer_calibration_for, write_true_calibrations
from tycho_sim.world import TAG_HEIGHT, marker_corners_world
from tycho_transformer.calibration import (POSE_DEFAULTS, BoardCalibration, calibration_yaml, camera_of,
                                          read_calibration_file)
from tycho_transformer.pose_fit import fit_camera_pose
from tycho_transformer.transform import CalibrationError, tag_poses

CAMERAS = load_layout()[1]
ORIGIN = (0.03, -0.02, 0.05)          # the board's pose in the simulator's world: the arena frame
SIZE = (1620, 1220)


def world_of_arena(points):
    c, s = math.cos(ORIGIN[2]), math.sin(ORIGIN[2])
    out = np.array(points, np.float64)
    out[..., :2] = out[..., :2] @ np.array([[c, -s], [s, c]]).T + ORIGIN[:2]
    return out


def true_model(camera):
    return camera.model_in_arena(ORIGIN, TAG_HEIGHT)


def angle_between(a, b):
    return math.degrees(math.acos(min(1.0, (np.trace(a @ b.T) - 1) / 2)))


@pytest.mark.parametrize('camera', CAMERAS, ids=lambda c: c.name)
def test_model_projects_as_opencv_and_back_projects_onto_the_tag_plane(camera):
    model = true_model(camera)
    rng = np.random.default_rng(1)
    points = np.column_stack([rng.uniform(-1.4, 1.4, (60, 2)), rng.uniform(0.0, 0.3, 60)])
    rvec, _ = cv2.Rodrigues(model.rotation)
    expected, _ = cv2.projectPoints(points, rvec, model.translation, model.matrix, None)
    assert np.allclose(model.project(points), expected.reshape(-1, 2), atol=1e-9)
    assert np.allclose(model.project(points), camera.project(world_of_arena(points)), atol=1e-9)
    plane = points.copy()
    plane[:, 2] = TAG_HEIGHT
    assert np.allclose(model.arena_from_pixels(model.project(plane)), plane[:, :2], atol=1e-12)
    assert np.allclose(model.arena_from_pixels(model.project(points), points[:, 2]), points[:, :2], atol=1e-12)
    assert math.degrees(model.off_vertical) == pytest.approx(math.degrees(math.acos(-camera.rotation[2, 2])))


def test_quaternions_and_the_file_keys_round_trip():
    rng = np.random.default_rng(2)
    for _ in range(50):
        rotation, _ = cv2.Rodrigues(rng.normal(0, 2, 3))
        assert np.allclose(rotation_of(quaternion_of(rotation)), rotation, atol=1e-12)
    model = true_model(CAMERAS[0])
    again = CameraModel.from_values(model.to_values())
    assert np.allclose(again.rotation, model.rotation, atol=1e-12)
    assert np.allclose(again.translation, model.translation, atol=1e-12)
    assert CameraModel.from_values(model.to_values(), tag_height=0.05).tag_height == 0.05
    # tf's camera frame in the arena: at the optical centre, its axes the camera's.
    position, quaternion = model.pose_in_arena()
    assert np.allclose(position, model.centre) and np.allclose(rotation_of(quaternion), model.rotation.T, atol=1e-12)
    assert np.allclose(world_of_arena(model.centre), CAMERAS[0].position, atol=1e-12)


@pytest.mark.parametrize('change, message', [
    (lambda v: v.pop('orientation'), 'no .orientation.'),
    (lambda v: v.update(camera_matrix=[0.0] * 9), 'not a pinhole'),
    (lambda v: v.update(orientation=[0.0, 0.0, 0.0, 0.0]), 'not a unit quaternion'),
    (lambda v: v.update(position=[0.0, 0.0, 0.1]), 'not above it'),
    (lambda v: v.update(orientation=[0.0, 0.0, 0.0, 1.0]), 'off the vertical'),   # looking up
    (lambda v: v.update(position='here'), 'camera_pose'),
])
def test_unusable_camera_poses_are_refused_with_what_is_wrong(change, message):
    values = true_model(CAMERAS[2]).to_values()
    change(values)
    with pytest.raises(CameraModelError, match=message):
        CameraModel.from_values(values)
    file_values = dict(transformer_calibration_for(CAMERAS[2], ORIGIN), camera_pose=values)
    with pytest.raises(CalibrationError, match='transformer_calibration.launch'):
        camera_of(file_values, 'c.yaml')


def test_an_old_file_without_a_pose_is_the_similarity_and_says_so():
    values = transformer_calibration_for(CAMERAS[0], ORIGIN)
    camera, description = camera_of(values, 'old.yaml')
    assert tuple(camera) == tuple(values[k] for k in ('x_offset', 'y_offset', 'angular_offset', 'scale_factor'))
    assert 'no camera_pose in old.yaml' in description and 'straight down' in description
    with_pose = dict(values, camera_pose=true_model(CAMERAS[0]).to_values())
    assert isinstance(camera_of(with_pose, 'new.yaml')[0], CameraModel)
    assert 'use_camera_pose is false' in camera_of(with_pose, 'new.yaml', use_pose=False)[1]


def test_the_true_calibrations_are_read_as_the_cameras_that_wrote_them(tmp_path):
    write_true_calibrations(str(tmp_path), arena_origin=ORIGIN)
    points = np.column_stack([np.random.default_rng(3).uniform(-1.4, 1.4, (40, 2)), np.full(40, TAG_HEIGHT)])
    for camera in CAMERAS:
        values, source = read_calibration_file(str(tmp_path / ('%s_transformer.yaml' % camera.name)))
        model, description = camera_of(values, source)
        assert isinstance(model, CameraModel), description
        assert np.allclose(model.project(points), camera.project(world_of_arena(points)), atol=1e-6)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted('%s_transformer.yaml' % c.name for c in CAMERAS)


def test_the_model_is_exact_where_the_similarity_is_centimetres_off():
    camera = CAMERAS[2]
    model, similarity = true_model(camera), camera_of(transformer_calibration_for(camera, ORIGIN), 's')[0]
    ids, corners, truth = [], [], []
    for k, (x, y) in enumerate([(1.2, 1.2), (-1.3, 1.1), (0.0, 0.0), (1.3, -1.25)]):
        world = world_of_arena(marker_corners_world(x, y, 0.4))
        ids.append(k)
        corners.append(camera.project(world))
        truth.append((x, y))
    exact = [(p.x, p.y) for p in tag_poses(ids, np.array(corners), model)]
    similar = [(p.x, p.y) for p in tag_poses(ids, np.array(corners), similarity)]
    assert np.abs(np.array(exact) - truth).max() < 1e-9
    assert np.hypot(*(np.array(similar) - truth).T).max() > 3e-3


def shrunk(corners, rng, by=0.3, noise=0.1):
    """Corners (…, 4, 2) as a detector finds them: `by` px inside the true ones, plus noise."""
    centre = corners.mean(axis=-2, keepdims=True)
    inward = (centre - corners) / np.linalg.norm(centre - corners, axis=-1, keepdims=True)
    return corners + by * inward + rng.normal(0, noise, corners.shape)


def board_frame(model, rng, x=0.0, y=0.0, yaw=0.0):
    """A PositionsFrame of the board at arena pose (x, y, yaw) as `model` sees it."""
    positions = board_tag_positions()
    c, s = math.cos(yaw), math.sin(yaw)
    corners = [model.project(marker_corners_world(x + c * positions[i][0] - s * positions[i][1],
                                                   y + s * positions[i][0] + c * positions[i][1], yaw))
               for i in CALIBRATION_TAG_IDS]
    return PositionsFrame(1, 0, np.array(CALIBRATION_TAG_IDS), shrunk(np.array(corners), rng))


def tour(camera, rng, places, reference_frames=30, frames_per_place=10, where=None):
    """The frames of a board tour: still at the arena origin, then still at `places` random places
    in the view (or where(rng) gives), with a frame of the board being carried between two."""
    model = true_model(camera)
    frames = [board_frame(model, rng) for _ in range(reference_frames)]
    done = 0
    while done < places:
        x, y = rng.uniform(-1.6, 1.6, 2) if where is None else where(rng)
        yaw = rng.uniform(-0.5, 0.5)
        first = board_frame(model, rng, x, y, yaw)
        if math.hypot(x, y) < 0.3 or not all(camera.sees(c, 4) for c in first.corners):
            continue
        frames.append(PositionsFrame(1, 0, np.array([38, 17]), first.corners[:2]))   # carried: partly in view
        frames += [first] + [board_frame(model, rng, x, y, yaw) for _ in range(frames_per_place - 1)]
        done += 1
    frames.append(PositionsFrame(1, 0, np.zeros(0, int), np.zeros((0, 4, 2))))
    return frames


def calibrate(camera, frames, settings=POSE_DEFAULTS):
    board = BoardCalibration(frames=30, pose=settings)
    board.set_intrinsics(camera.rectified_matrix, SIZE)
    for frame in frames:
        board.add(frame)
    return board


def view_error(model, truth):
    """Largest distance (m) on the tag plane between where two models put a grid of the image."""
    grid = np.array([[u, v] for u in np.linspace(0, SIZE[0] - 1, 9) for v in np.linspace(0, SIZE[1] - 1, 9)])
    return np.hypot(*(model.arena_from_pixels(grid) - truth.arena_from_pixels(grid)).T).max()


@pytest.mark.parametrize('camera', CAMERAS, ids=lambda c: c.name)
def test_the_pose_from_the_board_at_the_origin_and_laid_down_over_the_view_is_the_cameras(camera):
    board = calibrate(camera, tour(camera, np.random.default_rng(5), 12))
    assert board.complete
    calibration, residual, fit, problem = board.result()
    assert problem is None, problem
    truth = true_model(camera)
    position_error = np.linalg.norm(fit.model.centre - truth.centre)
    angle = angle_between(fit.model.rotation, truth.rotation)
    worst = view_error(fit.model, truth)
    print('%s: position %.2f mm, orientation %.4f deg, worst in the view %.2f mm (predicted 1-sigma %.2f)'
          % (camera.name, position_error * 1e3, angle, worst * 1e3, fit.view_error_mm))
    assert position_error < 2e-3 and angle < 0.05 and worst < 0.5e-3
    assert 0.01 < fit.reference_px < 0.1 and 0.01 < fit.placements_px < 0.1 and fit.placements == 12
    written = yaml.safe_load(calibration_yaml(calibration, residual, 30, fit))
    assert set(written) >= {'x_offset', 'y_offset', 'angular_offset', 'scale_factor', 'camera_pose'}
    model, description = camera_of(written, 'c.yaml')
    assert np.allclose(model.rotation, fit.model.rotation) and 'camera model' in description


def test_the_board_at_one_place_or_laid_down_in_one_corner_is_refused_with_the_empty_cells():
    camera = CAMERAS[0]
    alone = calibrate(camera, tour(camera, np.random.default_rng(6), 0))
    assert not alone.complete
    problem = alone.result()[3]
    assert problem.kind == 'calibration coverage' and 'top left' in problem.text
    corner = calibrate(camera, tour(camera, np.random.default_rng(7), 8, where=lambda rng: rng.uniform(-1.2, -0.9, 2)))
    assert not corner.complete and corner.result()[3].kind == 'calibration coverage'


def test_the_reference_is_one_spell_of_the_board_lying_still():
    camera = CAMERAS[2]
    rng = np.random.default_rng(8)
    model = true_model(camera)
    board = BoardCalibration(frames=30, pose=POSE_DEFAULTS)
    board.set_intrinsics(camera.rectified_matrix, SIZE)
    for _ in range(20):                       # 20 frames at one place, then moved: not the arena frame
        board.add(board_frame(model, rng, 0.5, 0.4, 0.2))
    for _ in range(30):
        board.add(board_frame(model, rng))
    assert board.reference_done and np.allclose(board.reference[0], model.project(
        np.column_stack([[board_tag_positions()[i] for i in CALIBRATION_TAG_IDS], np.full(9, TAG_HEIGHT)])), atol=0.3)


def test_a_mirrored_image_is_refused():
    camera = CAMERAS[1]
    frames = tour(camera, np.random.default_rng(9), 12)
    # A mirrored image (a camera driver's flip) shows a board no similarity matches: no view is taken.
    mirrored = calibrate(camera, [f._replace(corners=f.corners * (-1.0, 1.0) + (SIZE[0] - 1, 0.0)) for f in frames])
    assert mirrored.views == [] and mirrored.result()[3] is not None


def test_a_pose_that_does_not_fit_is_refused():
    camera = CAMERAS[1]
    frames = tour(camera, np.random.default_rng(10), 12)
    # A wrong pinhole (camera_info of another camera, or of the raw image): the centres cannot fit.
    board = BoardCalibration(frames=30, pose=POSE_DEFAULTS)
    wrong = camera.rectified_matrix.copy()
    wrong[0, 2] += 120.0
    wrong[0, 0] *= 0.9
    board.set_intrinsics(wrong, SIZE)
    for frame in frames:
        board.add(frame)
    problem = board.result()[3]
    assert problem.kind in ('calibration reprojection', 'calibration uncertain'), problem


def test_without_intrinsics_only_the_similarity_is_calibrated():
    camera = CAMERAS[2]
    board = BoardCalibration(frames=30, pose=POSE_DEFAULTS)
    board.set_intrinsics(None, SIZE)
    for frame in tour(camera, np.random.default_rng(11), 0):
        board.add(frame)
    assert board.complete and board.result()[2:] == (None, None)


def test_fit_on_noisy_centres_directly():
    camera = CAMERAS[2]
    rng = np.random.default_rng(12)
    model = true_model(camera)
    local = np.array([board_tag_positions()[i] for i in CALIBRATION_TAG_IDS])
    points = np.column_stack([local, np.full(9, TAG_HEIGHT)])
    reference = model.project(points) + rng.normal(0, 0.03, (9, 2))
    placements = []
    while len(placements) < 10:
        x, y, yaw = rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5), rng.uniform(-3, 3)
        c, s = math.cos(yaw), math.sin(yaw)
        placed = model.project(np.column_stack([local @ np.array([[c, s], [-s, c]]) + (x, y), np.full(9, TAG_HEIGHT)]))
        if camera.sees(placed, 20):
            placements.append(placed + rng.normal(0, 0.03, (9, 2)))
    fit = fit_camera_pose(model.matrix, SIZE, TAG_HEIGHT, TAG_HEIGHT, points, reference, np.array(placements), local)
    assert fit.placements == 10 and fit.placements_px < 0.06
    assert np.linalg.norm(fit.model.centre - model.centre) < 2e-3
    assert angle_between(fit.model.rotation, model.rotation) < 0.05
    assert view_error(fit.model, model) < 0.5e-3
