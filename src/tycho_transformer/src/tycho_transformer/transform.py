"""What the transformer computes: tag poses in the arena frame from pixel corners, through the camera.

Two ways from a pixel to the arena's tag plane. The camera model (tycho_common.camera_model, from a
calibration that found the camera's pose): each corner's ray meets the tag plane — exact for any
camera pose, tilted ones too. The original's similarity (`Calibration`): flip x (u' = −u, a
rotation of π about the camera's y axis, so that z points up like the arena's), translate by the
calibration offsets, scale to metres, rotate by −angular_offset — exact only for a camera looking
straight down (a 2° tilt puts the edges of the view about a centimetre off).
A tag's position is the mean of its four corners; its yaw is the direction of its corner 0 → corner 1
edge (the printed top edge). `top_edge` computes it from those two corners, as the original did;
`square_fit` from all four edges of the square (the same direction for a perfect square, with half the
noise: corners come rounded to whole pixels, and a 16 px edge then gives about 1.5° of yaw noise).
"""
import collections
import math

import numpy as np

from tycho_common.checks import Problem
from tycho_common.params import Param
from tycho_common.positions import usable_markers
from tycho_transformer.confirmation import marker_checks

class Calibration(collections.namedtuple('Calibration', 'x_offset y_offset angular_offset scale_factor')):
    """The original's transformer calibration, a similarity: x_offset, y_offset (px, x-negated image
    frame), angular_offset (rad), scale_factor (m/px at tag height). Exact only for a camera that
    looks straight down. Maps pixels as a tycho_common.camera_model.CameraModel does (the same three
    methods), so that the transformer uses either."""
    __slots__ = ()

    def arena_from_pixels(self, pixels):
        return arena_from_pixels(pixels, self)

    def metres_per_pixel(self):
        return self.scale_factor

    def view(self, image_size):
        width, height = image_size
        return self.arena_from_pixels([[0, 0], [width, 0], [width, height], [0, height]])


CALIBRATION_KEYS = Calibration._fields

CORNER_SIGMA = 0.15   # px: the corner noise stated while a camera's markers have not shown theirs
NOISE_SECONDS = 1.0   # s of frames (by their stamps) over which the corner noise is measured
NOISE_FLOOR = 0.05    # px: never stated better than this (noiseless synthetic images would claim ~0)
#: The median of σ²·χ²₄/4, what corner_variances gives for Gaussian corner errors of σ px, is this × σ².
MEDIAN_OF_VARIANCES = 0.8392
WHOLE_PIXEL_VARIANCE = 1.0 / 12.0   # px²: rounding a corner to whole pixels
#: A square's corners in cyclic order as complex numbers; turning it by 90° (× 1j) moves each to the next.
_SQUARE = np.array([-1 - 1j, 1 - 1j, 1 + 1j, -1 + 1j])


def measurement_covariance(camera, marker_size, yaw_estimate, corner_sigma):
    """Covariance (9 numbers: row-major 3 × 3 of x, y, yaw) of one tag pose from `camera` (a
    Calibration or a CameraModel), for corners with independent errors of `corner_sigma` px: the centre
    is the mean of four corners; the yaw is the direction of one edge (top_edge) or the mean of four
    (square_fit), over a side of marker_size / metres per pixel px. A camera with smaller pixels
    measures better, and says so; one whose pose its calibration knows less well (a camera model's
    uncertainty) measures worse by that much, so that a fusion leans on the better-calibrated cameras
    where views overlap."""
    metres_per_pixel = camera.metres_per_pixel()
    position = (corner_sigma * metres_per_pixel / 2.0) ** 2 + getattr(camera, 'uncertainty', 0.0) ** 2
    side = marker_size / metres_per_pixel
    yaw = (math.sqrt(2.0) * corner_sigma / side) ** 2 / (4.0 if yaw_estimate == 'square_fit' else 1.0)
    return (position, 0.0, 0.0, 0.0, position, 0.0, 0.0, 0.0, yaw)


def pose_covariance(planar):
    """The 6 × 6 pose covariance (36 numbers, x y z roll pitch yaw) of a 3 × 3 one of (x, y, yaw); z,
    roll and pitch 0, as the original."""
    out = [0.0] * 36
    for a, i in enumerate((0, 1, 5)):
        for b, j in enumerate((0, 1, 5)):
            out[6 * i + j] = planar[3 * a + b]
    return tuple(out)


#: Which tracker topic the transformer and the calibrator read; one definition for both nodes.
SUBPIXEL_CORNERS_PARAM = Param('subpixel_corners', False, bool, 'true: read tracker/marker_corners '
                               '(tycho_msgs/MarkerCorners, sub-pixel); false: tracker/positions_stamped (whole '
                               'pixels, the original)')

def corner_variances(corners):
    """(n,) px² per coordinate: how far each marker's four pixel corners (n, 4, 2) lie from the square
    that fits them best (a similarity: translation, rotation, scale), over its 8 − 4 degrees of
    freedom. Corners with independent errors of σ px give σ² on average; over a marker of 15–25 px
    a rectified image's perspective departs from a square by a few hundredths of a pixel."""
    corners = np.asarray(corners, np.float64).reshape(-1, 4, 2)
    z = corners[..., 0] + 1j * corners[..., 1]
    z = z - z.mean(axis=1, keepdims=True)
    spread = np.sum(np.abs(z) ** 2, axis=1)
    # The best fit a·square leaves spread − |Σ conj(w) z|² / Σ|w|²; corners in either turning order.
    fitted = np.maximum(np.abs(z @ _SQUARE.conj()), np.abs(z @ _SQUARE)) ** 2 / 8.0
    return np.maximum(spread - fitted, 0.0) / 4.0


class CornerNoise(object):
    """The standard deviation (px) of one camera's corners, which its covariances state: fixed
    (`fixed` px, whole-pixel corners adding their rounding), or measured from its markers' shapes:
    the median of corner_variances over the markers of the last NOISE_SECONDS s of frames (by their
    stamps; a bad quad does not move a median), CORNER_SIGMA while there are none. So a camera whose
    markers are smaller, blurred or noisier says so, rounding to whole pixels is in what is measured,
    and a recorded experiment transformed again gets the covariances its live run got once a second
    of its frames has passed."""

    def __init__(self, fixed=None, subpixel=True):
        rounding = 0.0 if subpixel else WHOLE_PIXEL_VARIANCE
        self.fixed = fixed is not None
        self.prior = (fixed if self.fixed else CORNER_SIGMA) ** 2 + rounding
        self.frames = collections.deque()     # (stamp s, corner variances of its markers)
        self.variance = self.prior

    @classmethod
    def from_params(cls, params):
        """From the transformer's ~corner_sigma (0: measured) and ~subpixel_corners."""
        return cls(params['corner_sigma'] or None, params['subpixel_corners'])

    @property
    def sigma(self):
        return math.sqrt(self.variance)

    def add(self, stamp, corners):
        """Takes the pixel corners (n, 4, 2) of the markers that became poses in the frame of `stamp`
        (s); a stamp more than NOISE_SECONDS before the last (a bag played again) starts over."""
        if self.fixed:
            return
        if self.frames and stamp < self.frames[-1][0] - NOISE_SECONDS:
            self.frames.clear()
        self.frames.append((stamp, corner_variances(corners)))
        while self.frames[0][0] <= stamp - NOISE_SECONDS:
            self.frames.popleft()
        variances = np.concatenate([v for _, v in self.frames])
        self.variance = (max(float(np.median(variances)) / MEDIAN_OF_VARIANCES, NOISE_FLOOR ** 2)
                         if len(variances) else self.prior)


class CameraGeometry(object):
    """What a transformer maps with: its camera (a Calibration or a CameraModel), the line that says
    which, and the covariance a pose of this camera gets for a corner noise (covariances)."""

    def __init__(self, camera, description, marker_size, yaw_estimate):
        self.camera, self.description = camera, description
        # The covariance is affine in the corner variance: computed per frame from these two.
        self._constant = np.array(measurement_covariance(camera, marker_size, yaw_estimate, 0.0))
        self._per_variance = np.array(measurement_covariance(camera, marker_size, yaw_estimate, 1.0)) - self._constant

    def covariances(self, corner_sigma):
        """(planar 3 × 3 of x, y, yaw: 9 numbers, full 6 × 6: 36) of a pose for corners of `corner_sigma` px."""
        planar = tuple((self._constant + self._per_variance * corner_sigma ** 2).tolist())
        return planar, pose_covariance(planar)

    def intrinsics_problem(self, projection, size):
        """Why images with camera_info `projection` (P, 12 numbers) and `size` are not those the camera
        model was calibrated on (focal lengths or principal point 0.5 px apart, another size), or None."""
        model = getattr(self.camera, 'matrix', None)
        if model is None:
            return None
        ours = (model[0, 0], model[1, 1], model[0, 2], model[1, 2])
        theirs = (projection[0], projection[5], projection[2], projection[6])
        if tuple(size) == self.camera.size and max(abs(a - b) for a, b in zip(ours, theirs)) <= 0.5:
            return None
        return Problem('camera_info differs from the calibration',
                       'camera_info (%d x %d, fx %.1f fy %.1f cx %.1f cy %.1f) is not the camera the calibration '
                       'found (%d x %d, fx %.1f fy %.1f cx %.1f cy %.1f): the intrinsics changed since; poses are '
                       'off until the transformer calibration is run again'
                       % (tuple(size) + tuple(theirs) + tuple(self.camera.size) + ours))


TagPose = collections.namedtuple('TagPose', 'tag_id x y yaw')
YAW_ESTIMATES = ('top_edge', 'square_fit')


def arena_from_pixels(pixels, calibration):
    """Arena coordinates (…, 2) of image points (…, 2)."""
    pixels = np.asarray(pixels, np.float64)
    a = (-pixels[..., 0] - calibration.x_offset) * calibration.scale_factor
    b = (pixels[..., 1] - calibration.y_offset) * calibration.scale_factor
    c, s = math.cos(calibration.angular_offset), math.sin(calibration.angular_offset)
    return np.stack([a * c + b * s, -a * s + b * c], axis=-1)


def tag_poses(ids, corners, camera, yaw_estimate='top_edge'):
    """[TagPose] of markers `ids` with pixel `corners` (n, 4, 2), in the arena frame, through `camera`
    (a Calibration or a CameraModel). A marker's corners on the tag plane are exact for a camera
    model, so their mean is the tag's centre."""
    arena = camera.arena_from_pixels(np.asarray(corners, np.float64).reshape(-1, 4, 2))
    centres = arena.mean(axis=1)
    c0, c1, c2, c3 = (arena[:, k] for k in range(4))
    direction = c1 - c0
    if yaw_estimate == 'square_fit':
        # The bottom edge points along the tag's x axis too; the two side edges, turned by −90°, too.
        side = (c1 - c2) + (c0 - c3)
        direction = direction + (c2 - c3) + np.stack([side[:, 1], -side[:, 0]], axis=-1)
    yaws = np.arctan2(direction[:, 1], direction[:, 0])
    return [TagPose(int(i), float(x), float(y), float(yaw))
            for i, (x, y), yaw in zip(ids, centres, yaws)]


def frame_poses(frame, camera, dictionary_size, image_size, yaw_estimate='top_edge', tag_size=None):
    """(poses, problems) of a decoded positions frame from an image of `image_size` (width, height):
    one pose per tag ID seen once whose marker is a plausible square inside the image — and, with
    `tag_size` (marker side m, tolerance), of a tag's size and not inside another marker
    (tycho_transformer.confirmation.marker_checks); problems: tycho_common.checks.Problem for every
    marker dropped. An ID detected twice in one frame is dropped: at least one of the two is another
    tag misread, and nothing tells which (the original kept the last, which could put a robot on its
    neighbour)."""
    frame, problems = usable_markers(frame, *image_size)
    if tag_size is not None:
        keep, not_tags = marker_checks(frame.ids, camera.arena_from_pixels(frame.corners), *tag_size)
        problems += not_tags
        frame = frame._replace(ids=frame.ids[keep], corners=frame.corners[keep])
    ids = frame.ids.tolist()
    keep = []
    for index, tag_id in enumerate(ids):
        if not 0 <= tag_id < dictionary_size:
            problems.append(Problem('tag outside the dictionary', 'tag ID %d is outside the dictionary (0 … %d); '
                                    'dropped' % (tag_id, dictionary_size - 1)))
        elif ids.count(tag_id) > 1:
            if ids.index(tag_id) == index:
                problems.append(Problem('tag seen twice', 'tag ID %d detected %d times in one frame (a misread '
                                        'tag?); dropped' % (tag_id, ids.count(tag_id))))
        else:
            keep.append(index)
    return tag_poses(frame.ids[keep], frame.corners[keep], camera, yaw_estimate), problems


class CalibrationError(ValueError):
    """Transformer calibration values missing or unusable."""


def calibration_from_values(values, source):
    """Calibration from {key: value}; CalibrationError naming `source` and the fix otherwise."""
    fix = ('run `roslaunch tycho_launchers transformer_calibration.launch` to calibrate the cameras')
    missing = [k for k in CALIBRATION_KEYS if values.get(k) is None]
    if missing:
        raise CalibrationError('transformer calibration incomplete: %s missing in %s; %s'
                               % (', '.join(missing), source, fix))
    numbers = {}
    for key in CALIBRATION_KEYS:
        value = values[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise CalibrationError('transformer calibration: %s = %r in %s is not a number; %s'
                                   % (key, value, source, fix))
        numbers[key] = float(value)
    if numbers['scale_factor'] <= 0:
        raise CalibrationError('transformer calibration: scale_factor = %r in %s must be > 0; %s'
                               % (numbers['scale_factor'], source, fix))
    return Calibration(**numbers)
