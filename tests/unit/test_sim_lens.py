"""The simulated lens and sensor against OpenCV's own models: projectPoints for the distortion,
demosaicing for the Bayer mosaic."""
import cv2
import numpy as np
import pytest

from tycho_sim.arena import load_layout
from tycho_sim.lens import BAYER_RGGB_TO_BGR, Lens, mosaic, subsamples

K = [[1201.6, 0.0, 812.4], [0.0, 1201.6, 607.9], [0.0, 0.0, 1.0]]
D = [-0.28, 0.09, 2e-4, -1.5e-4, -0.012]
SIZE = (1620, 1220)


@pytest.fixture(scope='module')
def lens():
    return Lens(K, D, SIZE)


def test_distortion_is_opencvs_plumb_bob(lens):
    rng = np.random.default_rng(1)
    ideal = rng.uniform([-200, -150], [1800, 1350], (500, 2))
    rays = np.hstack([(ideal - [812.4, 607.9]) / 1201.6, np.ones((500, 1))])
    expected = cv2.projectPoints(rays, np.zeros(3), np.zeros(3), np.array(K), np.array(D))[0].reshape(-1, 2)
    assert np.abs(lens.raw_from_ideal(ideal) - expected).max() < 1e-9


def test_undistortion_inverts_the_lens_over_the_whole_image(lens):
    map_x, map_y = lens.ideal_maps()
    assert map_x.shape == (SIZE[1], SIZE[0])
    raw = np.stack(np.meshgrid(np.arange(0, SIZE[0], 37.0), np.arange(0, SIZE[1], 41.0)), -1)
    ideal = np.stack([map_x[::41, ::37], map_y[::41, ::37]], -1)
    assert np.abs(lens.raw_from_ideal(ideal.astype(np.float64)) - raw).max() < 2e-3   # float32 maps
    # A barrel lens: the raw corners show what lies beyond the pinhole image's corners.
    assert map_x[0, 0] < -100 and map_y[-1, -1] > SIZE[1] + 100


def test_a_dot_drawn_through_the_maps_lands_where_opencv_projects_it(lens):
    ideal = np.zeros((2000, 2400), np.float32)
    offset = np.array([300.0, 300.0])          # the ideal picture extends beyond the raw image's view
    spot = np.array([1450.3, 1020.7])          # ideal pixel, near a corner where the lens bends most
    yy, xx = np.mgrid[0:2000, 0:2400]
    ideal[...] = np.exp(-((xx - spot[0] - offset[0]) ** 2 + (yy - spot[1] - offset[1]) ** 2) / (2 * 3.0 ** 2))
    map_x, map_y = lens.ideal_maps()
    raw = cv2.remap(ideal, map_x + offset[0], map_y + offset[1], cv2.INTER_LINEAR)
    total = raw.sum()
    centroid = np.array([(raw * np.arange(SIZE[0])[None, :]).sum(), (raw * np.arange(SIZE[1])[:, None]).sum()]) / total
    assert np.linalg.norm(centroid - lens.raw_from_ideal(spot)) < 0.05


def test_each_simulated_cameras_rectified_image_is_all_inside_its_raw_one():
    _, cameras = load_layout()
    for camera in cameras:
        P = np.reshape(camera.info['P'], (3, 4))[:, :3]
        assert camera.lens.distorts and camera.lens.shows_all_of(P), camera.name
        # Not trivially: a wider rectified view would show what the lens never saw.
        wider = P.copy()
        wider[0, 0] = wider[1, 1] = P[0, 0] * 0.8
        assert not camera.lens.shows_all_of(wider), camera.name


def test_the_mosaic_is_what_opencv_demosaics_as_rggb():
    rng = np.random.default_rng(2)
    # A smooth colour picture: demosaicing gives it back away from the edges.
    small = rng.uniform(40, 220, (12, 16, 3)).astype(np.float32)
    picture = cv2.resize(small, (320, 240), interpolation=cv2.INTER_CUBIC)
    picture = np.clip(picture, 0, 255).astype(np.uint8)
    raw = mosaic(picture)
    assert raw.shape == (240, 320) and raw.dtype == np.uint8
    assert np.array_equal(raw[0::2, 0::2], picture[0::2, 0::2, 2])      # red
    assert np.array_equal(raw[1::2, 1::2], picture[1::2, 1::2, 0])      # blue
    back = cv2.cvtColor(raw, BAYER_RGGB_TO_BGR)
    assert np.abs(back[4:-4, 4:-4].astype(int) - picture[4:-4, 4:-4]).mean() < 2.0
    # A patch of the sensor keeps the sensor's pattern.
    assert np.array_equal(mosaic(picture[3:20, 5:30], 5, 3), raw[3:20, 5:30])


@pytest.mark.parametrize('box', [(400, 300, 431, 322), (0, 0, 17, 9), (1603, 1211, 1620, 1220)])
def test_subsamples_are_the_maps_interpolated_at_the_sub_sample_positions(lens, box):
    maps = np.dstack(lens.ideal_maps())
    x0, y0, x1, y1 = box
    got = subsamples(maps, box, 3)
    offsets = (np.arange(3) + 0.5) / 3 - 0.5
    xs = (np.arange(x0, x1)[:, None] + offsets).reshape(-1).astype(np.float32)
    ys = (np.arange(y0, y1)[:, None] + offsets).reshape(-1).astype(np.float32)
    gx, gy = np.meshgrid(xs, ys)
    # Bilinear interpolation between pixel centres, the edges of the image held (in float64).
    h, w = maps.shape[:2]
    cx, cy = np.clip(gx, 0, w - 1), np.clip(gy, 0, h - 1)
    ix, iy = np.minimum(np.floor(cx).astype(int), w - 2), np.minimum(np.floor(cy).astype(int), h - 2)
    fx, fy = (cx - ix)[..., None], (cy - iy)[..., None]
    m = maps.astype(np.float64)
    expected = ((1 - fy) * ((1 - fx) * m[iy, ix] + fx * m[iy, ix + 1])
                + fy * ((1 - fx) * m[iy + 1, ix] + fx * m[iy + 1, ix + 1]))
    assert got.shape == expected.shape == ((y1 - y0) * 3, (x1 - x0) * 3, 2)
    assert np.abs(got - expected).max() < 1e-3           # px: float32
    assert np.allclose(subsamples(None, box, 3), np.dstack([gx, gy]))
