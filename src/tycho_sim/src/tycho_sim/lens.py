"""What a real camera does to the picture before any software sees it: its lens distorts (plumb_bob,
the model camera_calibration fits) and its sensor records one colour per pixel (a Bayer mosaic).

Pixel coordinates follow OpenCV (pixel centres at integers). "Ideal" pixels are those of the pinhole
camera K without distortion; "raw" pixels are the sensor's.
"""
import cv2
import numpy as np

#: OpenCV's demosaicing code for ROS's bayer_rggb8 (OpenCV names a pattern by its second row's
#: second and third pixels: R G / G B is its "BG").
BAYER_RGGB_TO_BGR = cv2.COLOR_BayerBG2BGR
BAYER_RGGB_TO_GREY = cv2.COLOR_BayerBG2GRAY
#: BGR channel recorded at (row % 2, column % 2) of an RGGB sensor.
RGGB_CHANNELS = np.array([[2, 1], [1, 0]], np.intp)


class Lens(object):
    """A plumb_bob lens: camera matrix K (3 × 3) and distortion D (k1, k2, p1, p2, k3) on an image of
    `size` (width, height)."""

    def __init__(self, K, D, size):
        self.K = np.asarray(K, np.float64).reshape(3, 3)
        self.D = np.zeros(5)
        self.D[:len(D)] = np.asarray(D, np.float64)
        self.size = (int(size[0]), int(size[1]))
        self._maps = None

    @property
    def distorts(self):
        return bool(np.any(self.D != 0.0))

    def raw_from_ideal(self, ideal):
        """Raw pixels (…, 2) where the lens images what the pinhole K shows at `ideal` pixels (…, 2)."""
        ideal = np.asarray(ideal, np.float64)
        fx, fy, cx, cy = self.K[0, 0], self.K[1, 1], self.K[0, 2], self.K[1, 2]
        x, y = (ideal[..., 0] - cx) / fx, (ideal[..., 1] - cy) / fy
        k1, k2, p1, p2, k3 = self.D
        r2 = x * x + y * y
        radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
        xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
        yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
        return np.stack([fx * xd + cx, fy * yd + cy], axis=-1)

    def ideal_from_raw(self, raw):
        """Ideal pixels (…, 2) of raw pixels (…, 2): the lens undone (iteratively, to 1e-6 px)."""
        raw = np.asarray(raw, np.float64)
        points = raw.reshape(-1, 1, 2)
        criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-12)
        ideal = cv2.undistortPointsIter(points, self.K, self.D, None, self.K, criteria)
        return ideal.reshape(raw.shape)

    def ideal_maps(self):
        """(map_x, map_y), float32, one entry per raw pixel: the ideal pixel it shows (for cv2.remap
        from an ideal picture to the raw one). Computed once."""
        if self._maps is None:
            w, h = self.size
            yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
            ideal = self.ideal_from_raw(np.stack([xx, yy], axis=-1))
            self._maps = (ideal[..., 0].astype(np.float32), ideal[..., 1].astype(np.float32))
        return self._maps

    def max_stretch(self):
        """The largest factor by which the lens enlarges a small distance anywhere in the raw image
        (1 at the centre; less towards the edges of a barrel lens)."""
        w, h = self.size
        raw = np.stack(np.meshgrid(np.linspace(0, w - 1, 33), np.linspace(0, h - 1, 25)), -1).reshape(-1, 2)
        ideal = self.ideal_from_raw(raw)
        step = 0.5
        dx = (self.raw_from_ideal(ideal + (step, 0)) - self.raw_from_ideal(ideal - (step, 0))) / (2 * step)
        dy = (self.raw_from_ideal(ideal + (0, step)) - self.raw_from_ideal(ideal - (0, step))) / (2 * step)
        jacobians = np.stack([dx, dy], axis=-1)
        return float(np.linalg.svd(jacobians, compute_uv=False).max())

    def shows_all_of(self, matrix):
        """Whether every pixel of the pinhole image of camera `matrix` (3 × 3, same size) lies inside the
        raw image: rectified into it, nothing is left black."""
        w, h = self.size
        along_x, along_y = np.linspace(0, w - 1, 2 * w - 1), np.linspace(0, h - 1, 2 * h - 1)
        border = np.concatenate([np.stack([along_x, np.full_like(along_x, y)], -1) for y in (0, h - 1)]
                                + [np.stack([np.full_like(along_y, x), along_y], -1) for x in (0, w - 1)])
        matrix = np.asarray(matrix, np.float64)
        rays = (border - matrix[:2, 2]) / np.diag(matrix)[:2]
        raw = self.raw_from_ideal(rays * np.diag(self.K)[:2] + self.K[:2, 2])
        return bool(np.all((raw >= -0.5) & (raw <= (w - 0.5, h - 0.5))))


def subsamples(maps, box, factor):
    """(h·factor, w·factor, 2) float32: where each of factor × factor sub-samples of the pixels of `box`
    (x0, y0, x1, y1) lies in the picture that `maps` (H × W × 2: the point each pixel shows, e.g. a
    lens's ideal_maps; None: the pixel itself) maps from — sub-sample (j, i) of pixel (u, v) at
    (u + (i + 0.5) / factor − 0.5, v + (j + 0.5) / factor − 0.5), the maps interpolated between pixel
    centres (the lens is smooth there). One definition for every renderer that draws through a lens."""
    x0, y0, x1, y1 = box
    if maps is None:
        offsets = (np.arange(factor) + 0.5) / factor - 0.5
        xs = (np.arange(x0, x1)[:, None] + offsets).reshape(-1)
        ys = (np.arange(y0, y1)[:, None] + offsets).reshape(-1)
        return np.dstack(np.meshgrid(xs, ys)).astype(np.float32)
    height, width = maps.shape[:2]
    # One pixel more on each side (where there is one): cv2.resize then interpolates across the box's
    # edges instead of clamping at them.
    left, top = min(x0, 1), min(y0, 1)
    right, bottom = min(width - x1, 1), min(height - y1, 1)
    padded = maps[y0 - top:y1 + bottom, x0 - left:x1 + right]
    big = cv2.resize(padded, (padded.shape[1] * factor, padded.shape[0] * factor), interpolation=cv2.INTER_LINEAR)
    return big[top * factor:(top + y1 - y0) * factor, left * factor:(left + x1 - x0) * factor]


def bayer_channels(x0, y0, width, height):
    """(height, width) BGR channel index that an RGGB sensor records at each pixel of the box whose
    top-left pixel is (x0, y0)."""
    rows = (np.arange(y0, y0 + height) % 2)[:, None]
    cols = (np.arange(x0, x0 + width) % 2)[None, :]
    return RGGB_CHANNELS[rows, cols]


def mosaic(bgr, x0=0, y0=0):
    """What an RGGB sensor records of the colour picture `bgr` (h × w × 3) whose top-left pixel sits at
    sensor pixel (x0, y0): one channel per pixel."""
    h, w = bgr.shape[:2]
    channels = bayer_channels(x0, y0, w, h)
    return np.take_along_axis(bgr, channels[..., None], axis=2)[..., 0]


class Rectifier(object):
    """What image_proc does to a raw image, for in-process tests and benchmarks (the deployed chain
    runs image_proc itself): demosaic (OpenCV's bilinear, image_proc's default) and resample into the
    rectified pinhole P with bilinear interpolation (image_proc's default)."""

    def __init__(self, info):
        size = (info['width'], info['height'])
        K = np.reshape(info['K'], (3, 3))
        R = np.reshape(info['R'], (3, 3))
        P = np.reshape(info['P'], (3, 4))[:, :3]
        self.maps = cv2.initUndistortRectifyMap(K, np.asarray(info['D'], np.float64), R, P, size, cv2.CV_16SC2)

    def colour(self, raw):
        return cv2.remap(cv2.cvtColor(raw, BAYER_RGGB_TO_BGR), *self.maps, cv2.INTER_LINEAR)

    def mono(self, raw):
        return cv2.remap(cv2.cvtColor(raw, BAYER_RGGB_TO_GREY), *self.maps, cv2.INTER_LINEAR)
