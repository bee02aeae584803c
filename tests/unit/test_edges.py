"""Corners from the marker's edges: exact on synthetic markers, never worse than OpenCV's on the
simulated arena, and left alone where there is no edge."""
import cv2
import numpy as np
import pytest

from tycho_sim.arena import Arena
from tycho_common import aruco
from tycho_common.aruco import MarkerDetector
from tycho_common.images import GreyFrame
from tycho_tracker.edges import corners_from_edges, read_boxes


def rotated_marker(angle_deg, side=18.0, centre=(60.3, 50.7), supersample=16, width=120, height=100):
    """A white image with a marker of `side` px turned by `angle_deg`, area-sampled, and its true
    corners (pixel centres at integers)."""
    bitmap = aruco.marker_image(aruco.get_dictionary('DICT_4X4_50'), 5, 6 * 20)
    size = (width * supersample, height * supersample)
    a = np.radians(angle_deg)
    rotation = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    half = side / 2
    corners = np.array(centre) + np.array([[-half, -half], [half, -half], [half, half], [-half, half]]) @ rotation.T
    source = np.array([[-0.5, -0.5], [119.5, -0.5], [119.5, 119.5]], np.float32)   # bitmap pixel edges
    target = ((corners[:3] + 0.5) * supersample - 0.5).astype(np.float32)
    big = cv2.warpAffine(bitmap, cv2.getAffineTransform(source, target), size, flags=cv2.INTER_NEAREST,
                         borderValue=255)
    grey = cv2.resize(big, (width, height), interpolation=cv2.INTER_AREA)
    return grey, corners


def test_synthetic_markers_at_every_angle():
    for angle in range(0, 360, 15):
        grey, truth = rotated_marker(angle)
        start = truth + np.random.default_rng(angle).uniform(-0.4, 0.4, truth.shape)
        refined = corners_from_edges(grey, start[None])[0]
        assert np.abs(refined - truth).max() < 0.08, (angle, refined - truth)


def test_read_boxes_hold_every_pixel_the_refinement_reads():
    # A small and a large marker: only the pixels inside read_boxes are the image's, the rest noise;
    # the refined corners are the same as on the whole image.
    small, small_truth = rotated_marker(30, side=12.0, centre=(30.2, 40.6), width=240, height=200)
    large, large_truth = rotated_marker(10, side=60.0, centre=(110.4, 90.2), width=240, height=200)
    grey = np.minimum(small, large)
    corners = np.stack([small_truth, large_truth]) + 0.3
    frame = GreyFrame(cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR), cv2.COLOR_BGR2GRAY)
    frame.grey[:] = np.random.default_rng(2).integers(0, 256, grey.shape, dtype=np.uint8)
    partial = frame.convert(read_boxes(corners))
    assert np.array_equal(corners_from_edges(partial, corners), corners_from_edges(grey, corners))
    assert not np.array_equal(partial, grey)                     # the noise is still there outside
    assert read_boxes(np.zeros((0, 4, 2))).shape == (0, 4)


def test_no_edge_keeps_the_input_corners():
    flat = np.full((100, 120), 128, np.uint8)
    corners = np.array([[[40.0, 40.0], [58.0, 40.0], [58.0, 58.0], [40.0, 58.0]]])
    assert np.array_equal(corners_from_edges(flat, corners), corners)
    assert corners_from_edges(flat, np.zeros((0, 4, 2))).shape == (0, 4, 2)


@pytest.mark.parametrize('output, bound', [('rectified', 0.5), ('raw', 0.8)])
def test_simulated_arena_corners_closer_than_opencvs(output, bound):
    """Also through the lens, the Bayer mosaic and image_proc's resampling, which blur the edges
    (p95 0.72 px there, against 0.44 px on images drawn rectified)."""
    arena = Arena(scenario='robots', robot_ids=range(20), seed=2, realism='default', camera_output=output)
    detector = MarkerDetector(parameter_overrides={'minMarkerPerimeterRate': 0.015, 'cornerRefinementWinSize': 2})
    before, after = [], []
    for _ in range(3):
        arena.step(0.8)
        frames, truths = arena.render(), arena.ground_truth()
        truth_of = {t.tag_id: t for t in truths}
        for camera, grey in zip(arena.cameras, arena.tracked_images(frames)):
            ids, corners = detector.detect(grey)
            refined = corners_from_edges(grey, corners)
            for tag_id, found, better in zip(ids.tolist(), corners, refined):
                true = truth_of[tag_id].corners.get(camera.name) if tag_id in truth_of else None
                if true is not None:
                    before.append(np.hypot(*(found - true).T).mean())
                    after.append(np.hypot(*(better - true).T).mean())
    assert len(after) > 60
    assert np.median(after) < 0.6 * np.median(before)
    assert np.percentile(after, 95) < bound


def test_markers_of_different_sizes_in_one_image():
    small, small_truth = rotated_marker(20, side=18.0, centre=(30.2, 30.6))
    large, large_truth = rotated_marker(-35, side=56.0, centre=(80.4, 55.1))
    grey = np.minimum(small, large)
    start = np.stack([small_truth, large_truth]) + 0.3
    refined = corners_from_edges(grey, start)
    assert np.abs(refined - np.stack([small_truth, large_truth])).max() < 0.08
