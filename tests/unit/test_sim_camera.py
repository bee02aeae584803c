"""Projection of arena points to pixels and back, and camera_info files."""
import math
import os

import cv2
import numpy as np
import pytest

from tycho_sim.arena import CONFIG_DIR, load_layout, transformer_calibration_for
from tycho_sim.camera import (Camera, CalibrationFileError, camera_info_yaml, load_camera_info,
                              scaled_camera_info)


def make_camera(yaw=0.0, position=(0.2, -0.1, 3.0), focal=1000.0, tilt=(0.0, 0.0)):
    info = {'camera_name': 'c', 'width': 1620, 'height': 1220, 'distortion_model': 'plumb_bob',
            'D': [0.0] * 5, 'K': [focal, 0, 800.0, 0, focal, 600.0, 0, 0, 1], 'R': [1, 0, 0, 0, 1, 0, 0, 0, 1],
            'P': [focal, 0, 800.0, 0, 0, focal, 600.0, 0, 0, 0, 1, 0]}
    return Camera('c', info, position, yaw, tilt)


def test_point_below_the_camera_is_at_the_principal_point():
    cam = make_camera()
    assert np.allclose(cam.project([0.2, -0.1, 0.14]), [800.0, 600.0])


def test_known_points_project_where_a_pinhole_puts_them():
    cam = make_camera(yaw=0.0)
    # 0.5 m along world +x at depth 2.86 m: image x grows; world +y is image up (y decreases).
    assert np.allclose(cam.project([0.7, -0.1, 0.14]), [800.0 + 1000.0 * 0.5 / 2.86, 600.0])
    assert np.allclose(cam.project([0.2, 0.4, 0.14]), [800.0, 600.0 - 1000.0 * 0.5 / 2.86])
    rotated = make_camera(yaw=math.pi / 2)
    # With the image x axis along world +y, a point on world +y is to the right.
    assert np.allclose(rotated.project([0.2, 0.4, 0.14]), [800.0 + 1000.0 * 0.5 / 2.86, 600.0])


@pytest.mark.parametrize('yaw', [-3.0, -1.2, 0.0, 0.4, 1.5708, 2.9])
@pytest.mark.parametrize('tilt', [(0.0, 0.0), (0.035, -0.02)])
def test_project_then_unproject_returns_the_point(yaw, tilt):
    cam = make_camera(yaw=yaw, tilt=tilt)
    points = np.random.default_rng(1).uniform(-1.5, 1.5, (50, 3))
    points[:, 2] = 0.14
    assert np.allclose(cam.unproject(cam.project(points), 0.14), points, atol=1e-9)


@pytest.mark.parametrize('tilt', [(0.0, 0.0), (0.0349, 0.0), (0.0, -0.0349), (0.02, 0.03)])
def test_tilted_projection_is_opencvs(tilt):
    cam = make_camera(yaw=0.7, tilt=tilt)
    points = np.random.default_rng(2).uniform(-1.2, 1.2, (40, 3))
    points[:, 2] = np.random.default_rng(3).uniform(0.0, 0.3, 40)
    rvec, _ = cv2.Rodrigues(cam.rotation)
    expected, _ = cv2.projectPoints(points, rvec, -cam.rotation @ cam.position, cam.rectified_matrix, None)
    assert np.allclose(cam.project(points), expected.reshape(-1, 2), atol=1e-9)
    # The camera's optical axis is tipped from the vertical by the tilt.
    assert math.degrees(math.acos(-cam.rotation[2, 2])) == pytest.approx(
        math.degrees(math.acos(math.cos(tilt[0]) * math.cos(tilt[1]))), abs=1e-9)


def test_tilting_about_the_image_x_axis_moves_the_view_along_image_y():
    straight, tipped = make_camera(), make_camera(tilt=(0.02, 0.0))
    below = [0.2, -0.1, 0.14]
    shift = tipped.project(below) - straight.project(below)
    assert abs(shift[0]) < 1e-9 and abs(shift[1]) == pytest.approx(1000.0 * math.tan(0.02), rel=1e-9)


@pytest.mark.parametrize('tilt', [(0.0, 0.0), (0.03, -0.02)])
def test_plane_homography_equals_projection_on_the_tag_plane(tilt):
    cam = make_camera(yaw=0.7, tilt=tilt)
    H = cam.world_to_pixel_homography(0.14)
    points = np.array([[0.3, 0.2, 0.14], [-1.2, 0.9, 0.14], [1.1, -1.3, 0.14]])
    mapped = np.column_stack([points[:, :2], np.ones(3)]) @ H.T
    assert np.allclose(mapped[:, :2] / mapped[:, 2:], cam.project(points))
    assert make_camera(yaw=0.7).metres_per_pixel(0.14) == pytest.approx(2.86 / 1000.0)


def test_camera_info_yaml_round_trip(tmp_path):
    info = load_camera_info(os.path.join(CONFIG_DIR, 'camera_2_calibration.yaml'))
    path = tmp_path / 'cam.yaml'
    path.write_text(camera_info_yaml(info))
    assert load_camera_info(str(path)) == info


def test_broken_camera_info_names_the_file(tmp_path):
    path = tmp_path / 'broken.yaml'
    path.write_text('image_width: 10\n')
    with pytest.raises(CalibrationFileError, match='broken.yaml'):
        load_camera_info(str(path))


def test_scaled_camera_keeps_the_same_view():
    info = load_camera_info(os.path.join(CONFIG_DIR, 'camera_0_calibration.yaml'))
    full = Camera('a', info, (0, 0, 2.5), 0.3)
    half = Camera('b', scaled_camera_info(info, 810, 610), (0, 0, 2.5), 0.3)
    point = [0.4, -0.3, 0.14]
    assert np.allclose((full.project(point) + 0.5) / 2 - 0.5, half.project(point))
    with pytest.raises(ValueError):
        scaled_camera_info(info, 800, 800)


def test_layout_every_area_point_is_seen_by_two_cameras():
    area, cameras = load_layout()
    assert area == (3.0, 3.0)
    xs = np.linspace(-1.5, 1.5, 31)
    for x in xs:
        for y in xs:
            seen = sum(cam.sees(cam.project([x, y, 0.14])) for cam in cameras)
            assert seen >= 2, (x, y)
    central = cameras[2]
    corners = [[sx * 1.5, sy * 1.5, 0.14] for sx in (-1, 1) for sy in (-1, 1)]
    assert central.sees(central.project(corners))


def similarity_error(cam, cal, origin, arena_xy):
    """m between `arena_xy` and where the transformer's formula (the original's) puts its pixel."""
    c, s = math.cos(origin[2]), math.sin(origin[2])
    world = np.array(origin[:2]) + np.array([[c, -s], [s, c]]) @ arena_xy
    u, v = cam.project([world[0], world[1], 0.14])
    a = (-u - cal['x_offset']) * cal['scale_factor']
    b = (v - cal['y_offset']) * cal['scale_factor']
    theta = cal['angular_offset']
    got = (a * math.cos(theta) + b * math.sin(theta), -a * math.sin(theta) + b * math.cos(theta))
    return float(np.hypot(*(np.array(got) - arena_xy)))


def test_transformer_calibration_of_a_camera_maps_pixels_to_the_arena():
    _, cameras = load_layout()
    origin = (0.05, -0.03, 0.2)
    for tipped in cameras:
        # Looking straight down, the similarity is exact everywhere.
        cam = Camera(tipped.name, tipped.info, tipped.position, tipped.yaw)
        cal = transformer_calibration_for(cam, origin)
        for arena_xy in ([0.3, -0.2], [-1.2, 1.3]):
            assert similarity_error(cam, cal, origin, np.array(arena_xy)) < 1e-9
        # Tipped by the layout's tilt, it is only right near the board: millimetres off across the view.
        cal = transformer_calibration_for(tipped, origin)
        assert similarity_error(tipped, cal, origin, np.array([0.1, 0.05])) < 1e-3
        far = [similarity_error(tipped, cal, origin, np.array(xy)) for xy in ([1.3, 1.3], [-1.3, 1.3], [1.3, -1.3])]
        assert max(far) > 2e-3, (tipped.name, far)


def test_a_tag_in_view_near_the_edge_is_not_usable():
    from tycho_sim.evaluation import tags_in_view, tags_usable
    _, cameras = load_layout()
    camera = cameras[0]
    # Walk a tag from the image's centre towards its right edge (arena origin: the world's).
    centre = camera.position[:2]
    steps = [(k, (centre[0] + 0.002 * k, centre[1], 0.0)) for k in range(2000)]
    in_view = [k for k, pose in steps if tags_in_view(camera, {0: pose}, (0.0, 0.0, 0.0))]
    usable = [k for k, pose in steps if tags_usable(camera, {0: pose}, (0.0, 0.0, 0.0))]
    assert usable and set(usable) < set(in_view)
    assert in_view[-1] - usable[-1] >= 2       # the last few millimetres before the edge: seen, not taken
