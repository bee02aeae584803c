"""The crop file and its mask (tycho_common.crop: the original's schema and its checks) and the
cropper's pure logic: display ↔ image coordinates, the click session and where the windows go."""
import os

import numpy as np
import pytest

from tycho_common.crop import (CALIBRATION_COMMAND, CropFileError, CropSource, apply_mask, clamp_polygon, load_polygon,
                               polygon_mask, polygon_yaml, vertices_from_mapping)
from tycho_cropper.calibration import CropSession, display_from_image, image_from_display, window_position

SQUARE = [(10, 20), (50, 20), (50, 60), (10, 60)]


def test_mask_inside_and_outside_whichever_way_the_vertices_turn():
    mask = polygon_mask(SQUARE, 80, 70)
    assert mask.shape == (70, 80) and mask.dtype == np.uint8
    assert mask[40, 30] == 255 and mask[20, 10] == 255 and mask[60, 50] == 255     # inside, and the vertices
    assert mask[19, 30] == 0 and mask[40, 9] == 0 and mask[61, 30] == 0 and mask[40, 51] == 0
    assert mask.sum() == 255 * 41 * 41
    assert np.array_equal(polygon_mask(SQUARE[::-1], 80, 70), mask)
    triangle = polygon_mask([(0, 0), (79, 0), (0, 69)], 80, 70)
    assert triangle[5, 5] == 255 and triangle[65, 75] == 0


def test_apply_mask_blacks_out_only_outside_in_colour_and_grey():
    rng = np.random.default_rng(1)
    bgr = rng.integers(1, 256, (70, 80, 3), dtype=np.uint8)
    mask = polygon_mask(SQUARE, 80, 70)
    out = apply_mask(bgr, np.repeat(mask[:, :, None], 3, axis=2))
    assert np.array_equal(out[mask > 0], bgr[mask > 0]) and not out[mask == 0].any()
    grey = bgr[:, :, 0]
    assert np.array_equal(apply_mask(grey, mask)[mask > 0], grey[mask > 0])


def test_display_to_image_rounds_and_clamps():
    assert image_from_display(100, 50, 0.8, 1620, 1220) == (125, 62)        # 62.5 → 62 (round half to even)
    assert image_from_display(100.4, 80.5, 0.8, 1620, 1220) == (126, 101)   # the original truncated: 125, 100
    assert image_from_display(-3, 2000, 0.8, 1620, 1220) == (0, 1219)
    assert image_from_display(1295.9, 975.9, 0.8, 1620, 1220) == (1619, 1219)
    x, y = display_from_image(125, 62, 0.8)
    assert (x, y) == pytest.approx((100.0, 49.6))
    for u in range(0, 1620, 7):      # a click on a drawn vertex gives that vertex back
        assert image_from_display(*display_from_image(u, 1219 - u % 1220, 0.8), 0.8, 1620, 1220) == (u, 1219 - u % 1220)


def test_yaml_round_trip_in_the_original_schema(tmp_path):
    text = polygon_yaml(SQUARE)
    assert text.splitlines()[0] == 'point_0 : [10, 20]'
    path = tmp_path / 'camera_0_cropper.yaml'
    path.write_text(text)
    assert load_polygon(str(path)) == SQUARE
    path.write_text('point_1: [3.6, 4]\npoint_0: [1, 2, 7]\npoint_2: [9, 0]\ncomment: ignored\n')
    assert load_polygon(str(path)) == [(1, 2), (4, 4), (9, 0)]      # only the first two numbers, rounded


@pytest.mark.parametrize('text, says', [
    (None, 'cannot be read'),
    ('point_0: [1, 2\n', 'not YAML'),
    ('- [1, 2]\n', 'expected a mapping'),
    ('', 'expected a mapping'),
    ('point_0: [1, 2]\npoint_1: [5, 2]\n', 'at least 3 vertices (it has 2)'),
    ('point_0: [1, 2]\npoint_1: [5, 2]\npoint_3: [5, 9]\n', 'point_2 is missing'),
    ('point_0: [1, 2]\npoint_1: [5, 2]\npoint_2: [9, 2]\n', 'no area'),
    ('point_0: [1, 2]\npoint_1: [5, .nan]\npoint_2: [9, 7]\n', 'point_1 must be [x, y]'),
    ('point_0: [1]\npoint_1: [5, 3]\npoint_2: [9, 7]\n', 'point_0 must be [x, y]'),
    ('point_0: [true, 2]\npoint_1: [5, 3]\npoint_2: [9, 7]\n', 'point_0 must be [x, y]'),
    ('point_0: "1, 2"\npoint_1: [5, 3]\npoint_2: [9, 7]\n', 'point_0 must be [x, y]'),
    # Large or deep files, found by hostile testing: refused before or without unbounded work.
    (''.join('point_%d : [%d, %d]\n' % (k, k % 1600, k // 1600) for k in range(200000)), 'larger than 64 kB'),
    ('point_0: [%s, 2]\npoint_1: [5, 3]\npoint_2: [9, 7]\n' % ('9' * 401), 'point_0 must be [x, y]'),
    ('point_0: %s1%s\n' % ('[' * 20000, ']' * 20000), 'deeper than 8 levels'),
    (''.join('point_%d : [%d, %d]\n' % (k, k, k * k % 97) for k in range(1500)), '1500 vertices (at most 1000)'),
    ('point_0: [1e300, 2]\npoint_1: [5, 3]\npoint_2: [9, 7]\n', 'point_0 must be [x, y]'),
    ('point_0: "[[[["\npoint_1: [5, 3]\npoint_2: [9, 7]\n', 'point_0 must be [x, y]'),
])
def test_broken_crop_files_name_the_file_and_the_command(tmp_path, text, says):
    path = tmp_path / 'camera_1_cropper.yaml'
    if text is not None:
        path.write_text(text)
    with pytest.raises(CropFileError) as error:
        load_polygon(str(path))
    assert says in str(error.value) and str(path) in str(error.value) and CALIBRATION_COMMAND in str(error.value)


def test_clamping_to_the_image():
    assert clamp_polygon(SQUARE, 80, 70) == (SQUARE, False)
    assert clamp_polygon([(-5, 3), (100, 3), (40, 90)], 80, 70) == ([(0, 3), (79, 3), (40, 69)], True)
    with pytest.raises(ValueError):
        vertices_from_mapping({'point_0': [0, 0], 'point_1': [0, 0], 'point_2': [0, 0]})


def test_crop_source_builds_each_mask_once_and_follows_the_file(tmp_path):
    path = tmp_path / 'crop.yaml'
    source = CropSource(str(path), recheck=1.0)
    mask, problem, warning = source.mask((70, 80), now=0.0)
    assert mask is None and 'cannot be read' in problem.text and problem.kind == 'crop file unreadable'
    path.write_text(polygon_yaml(SQUARE))
    assert source.mask((70, 80), now=0.5)[1] is not None          # not re-read within `recheck`
    mask, problem, warning = source.mask((70, 80), now=1.5)
    assert problem is None and warning is None and mask.shape == (70, 80) and mask[40, 30] == 255
    assert source.mask((70, 80), now=1.6)[0] is mask               # cached
    colour = source.mask((70, 80, 3), now=1.7)[0]
    assert colour.shape == (70, 80, 3) and colour[40, 30].tolist() == [255, 255, 255]
    path.write_text(polygon_yaml([(0, 0), (200, 0), (0, 200)]))
    os.utime(str(path), ns=(10 ** 18, 10 ** 18))
    mask, problem, warning = source.mask((70, 80), now=3.0)
    assert problem is None and 'moved to its edge' in warning and mask[69, 0] == 255 and mask[69, 79] == 0
    path.write_text(polygon_yaml([(100, 100), (200, 100), (150, 200)]))          # wholly outside the image
    os.utime(str(path), ns=(2 * 10 ** 18, 2 * 10 ** 18))
    mask, problem, warning = source.mask((70, 80), now=4.5)
    assert mask is None and 'no area' in problem.text and CALIBRATION_COMMAND in problem.text


def test_session_adds_undoes_and_closes_only_with_three_vertices():
    session = CropSession(0.5)
    session.add(10, 10)
    assert session.vertices == [] and 'no image yet' in session.message
    session.set_image_size(200, 100)
    session.add(10, 10)
    session.add(90.2, 10)
    assert session.vertices == [(20, 20), (180, 20)]
    assert session.close() is None and 'at least 3 vertices (it has 2)' in session.message
    session.add(90, 49.9)
    session.undo()
    assert session.vertices == [(20, 20), (180, 20)]
    session.add(500, 500)
    assert session.close() == [(20, 20), (180, 20), (199, 99)]
    with pytest.raises(ValueError):
        CropSession(0.0)


def test_windows_side_by_side_where_they_fit():
    assert [window_position(i, 600, 500, 1920, 1080) for i in range(3)] == [(0, 0), (608, 0), (1216, 0)]
    assert window_position(2, 1296, 1000, 1920, 1080) == (80, 80)      # cascaded: they cannot all fit
    assert window_position(1, 900, 500, 1920, 1080) == (908, 0)
    assert window_position(2, 900, 500, 1920, 1080) == (0, 508)


def test_crop_blacks_out_and_warns_once_per_new_warning(tmp_path):
    path = tmp_path / 'crop.yaml'
    path.write_text(polygon_yaml([(0, 0), (200, 0), (0, 200)]))
    source, warnings = CropSource(str(path)), []
    image = np.full((70, 80), 9, np.uint8)
    for now in (0.0, 0.1):
        cropped, problem = source.crop(image, now, warnings.append)
        assert problem is None and cropped[69, 0] == 9 and cropped[69, 79] == 0
    assert len(warnings) == 1 and 'moved to its edge' in warnings[0]
    assert source.crop(image, 0.2, warnings.append)[0] is not None and len(warnings) == 1
    path.unlink()
    cropped, problem = CropSource(str(path)).crop(image, 0.0, warnings.append)
    assert cropped is None and 'cannot be read' in problem.text
