"""A calibrated camera as it hangs above the arena: the pinhole of the images the trackers read
(image_proc's rectified image, camera_info's P) and the camera's pose in the arena frame. What the
transformer projects marker corners through, what tf2 publishes, and what the calibration estimates.

Frames: the arena frame (odom) has z up, its origin on the floor below the calibration board's centre
tag. The camera frame is the optical frame of REP 103: x right and y down in the image, z along the
optical axis. `rotation` turns arena coordinates into camera coordinates and `translation` is the
arena origin in camera coordinates (OpenCV's rvec / tvec convention): p_cam = rotation · p_arena +
translation.
"""
import math

import numpy as np

MIN_HEIGHT_ABOVE_PLANE = 0.1   # m: a camera closer to the tag plane than this is no overhead camera
MAX_OFF_VERTICAL = math.radians(60.0)   # the optical axis must point down, within this of the vertical


def quaternion_of(rotation):
    """Unit quaternion (x, y, z, w) of a 3 × 3 rotation matrix, w ≥ 0."""
    m = np.asarray(rotation, np.float64)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = 2.0 * math.sqrt(1.0 + trace)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, s / 4.0]
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(1.0 + m[i, i] - m[j, j] - m[k, k])
        q = [0.0] * 4
        q[i], q[j], q[k] = s / 4.0, (m[j, i] + m[i, j]) / s, (m[k, i] + m[i, k]) / s
        q[3] = (m[k, j] - m[j, k]) / s
    q = np.array(q)
    q /= np.linalg.norm(q)
    return q if q[3] >= 0 else -q


def rotation_of(quaternion):
    """3 × 3 rotation matrix of a quaternion (x, y, z, w), normalised first."""
    x, y, z, w = np.asarray(quaternion, np.float64) / np.linalg.norm(quaternion)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


class CameraModelError(ValueError):
    """A camera model that cannot be used (the message names what is wrong)."""


class CameraModel(object):
    """matrix: 3 × 3 pinhole of the rectified image; rotation, translation: arena → camera; size:
    (width, height) px of the image; tag_height: m above the floor of the plane the tags move in."""

    def __init__(self, matrix, rotation, translation, size, tag_height):
        self.matrix = np.asarray(matrix, np.float64).reshape(3, 3)
        self.rotation = np.asarray(rotation, np.float64).reshape(3, 3)
        self.translation = np.asarray(translation, np.float64).reshape(3)
        self.size = (int(size[0]), int(size[1]))
        self.tag_height = float(tag_height)
        #: m, 1 σ of a position this model gives from its pose's own error, as its calibration
        #: predicted it (camera_pose fit view_error_mm); 0: not known.
        self.uncertainty = 0.0
        self._inverse_matrix = np.linalg.inv(self.matrix)

    @property
    def centre(self):
        """The camera's optical centre in the arena frame."""
        return -self.rotation.T @ self.translation

    def project(self, points):
        """Pixels (…, 2) of arena points (…, 3)."""
        cam = np.asarray(points, np.float64) @ self.rotation.T + self.translation
        image = cam @ self.matrix.T
        return image[..., :2] / image[..., 2:]

    def arena_from_pixels(self, pixels, height=None):
        """Arena (x, y) (…, 2) where the rays through `pixels` (…, 2) meet the plane z = `height`
        (default: tag_height)."""
        height = self.tag_height if height is None else height
        pixels = np.asarray(pixels, np.float64)
        rays = (pixels @ self._inverse_matrix[:, :2].T + self._inverse_matrix[:, 2]) @ self.rotation
        centre = self.centre
        along = (height - centre[2]) / rays[..., 2]
        return centre[:2] + along[..., None] * rays[..., :2]

    def metres_per_pixel(self, height=None):
        """Size on the tag plane of one pixel at the image centre (mean of both directions)."""
        centre = np.array([(self.size[0] - 1) / 2.0, (self.size[1] - 1) / 2.0])
        points = self.arena_from_pixels(np.array([centre, centre + (1.0, 0.0), centre + (0.0, 1.0)]), height)
        return float((np.hypot(*(points[1] - points[0])) + np.hypot(*(points[2] - points[0]))) / 2.0)

    def view(self, image_size=None):
        """(4, 2) arena outline on the tag plane of an image of `image_size` (default: the model's):
        its top-left, top-right, bottom-right and bottom-left corners."""
        width, height = self.size if image_size is None else image_size
        return self.arena_from_pixels(np.array([[-0.5, -0.5], [width - 0.5, -0.5], [width - 0.5, height - 0.5],
                                                [-0.5, height - 0.5]]))

    @property
    def off_vertical(self):
        """Angle (rad) between the optical axis and straight down."""
        return math.acos(max(-1.0, min(1.0, -self.rotation[2, 2])))

    def pose_in_arena(self):
        """(position (3,), quaternion (x, y, z, w)) of the camera's optical frame in the arena frame:
        the transform arena → camera frame that tf2 publishes."""
        return self.centre, quaternion_of(self.rotation.T)

    def problem(self):
        """Why this cannot be an overhead camera of the arena, or None: values not finite, not a
        rotation, the camera below (or at) the tag plane, or not looking down — what a mirrored
        image or a wrong solution gives."""
        values = np.concatenate([self.matrix.ravel(), self.rotation.ravel(), self.translation])
        if not np.all(np.isfinite(values)):
            return 'values that are not finite numbers'
        if not np.allclose(self.rotation @ self.rotation.T, np.eye(3), atol=1e-6) or np.linalg.det(self.rotation) < 0:
            return 'an orientation that is not a rotation'
        if not (self.matrix[0, 0] > 0 and self.matrix[1, 1] > 0):
            return 'focal lengths that are not positive'
        height = self.centre[2] - self.tag_height
        if not height > MIN_HEIGHT_ABOVE_PLANE:
            return ('the camera %.3f m from the tag plane, not above it (a mirrored image or a board seen from '
                    'below?)' % height)
        if not self.off_vertical < MAX_OFF_VERTICAL:
            return 'the camera looks %.0f° off the vertical, not down at the arena' % math.degrees(self.off_vertical)
        return None

    def to_values(self):
        """The model as plain YAML values (the calibration file's camera_pose)."""
        position, orientation = self.pose_in_arena()
        return {'image_width': self.size[0], 'image_height': self.size[1],
                'camera_matrix': [float(v) for v in self.matrix.ravel()],
                'position': [float(v) for v in position], 'orientation': [float(v) for v in orientation],
                'tag_height': self.tag_height}

    @classmethod
    def from_values(cls, values, tag_height=None):
        """A model from to_values()'s mapping (tag_height: another tag plane than the calibrated
        one); CameraModelError naming the key for anything missing or unusable."""
        if not isinstance(values, dict):
            raise CameraModelError('camera_pose is not a mapping')
        try:
            matrix = np.array(values['camera_matrix'], np.float64).reshape(3, 3)
            position = np.array(values['position'], np.float64).reshape(3)
            orientation = np.array(values['orientation'], np.float64).reshape(4)
            size = (int(values['image_width']), int(values['image_height']))
            plane = float(values['tag_height'] if tag_height is None else tag_height)
        except KeyError as error:
            raise CameraModelError('camera_pose has no %s' % error)
        except (TypeError, ValueError) as error:
            raise CameraModelError('camera_pose: %s' % error)
        if not (np.all(np.isfinite(matrix)) and matrix[0, 0] > 0 and matrix[1, 1] > 0
                and np.allclose(matrix[2], (0.0, 0.0, 1.0)) and matrix[1, 0] == 0.0):
            raise CameraModelError('camera_pose: camera_matrix %s is not a pinhole camera matrix' % matrix.ravel().tolist())
        if not (np.all(np.isfinite(orientation)) and np.linalg.norm(orientation) > 0.5):
            raise CameraModelError('camera_pose: orientation %s is not a unit quaternion' % orientation.tolist())
        rotation = rotation_of(orientation).T
        model = cls(matrix, rotation, -rotation @ position, size, plane)
        problem = model.problem()
        if problem:
            raise CameraModelError('camera_pose: ' + problem)
        fit = values.get('fit')
        view_error = fit.get('view_error_mm', 0.0) if isinstance(fit, dict) else 0.0
        if isinstance(view_error, (int, float)) and not isinstance(view_error, bool) and 0 <= view_error < 1e3:
            model.uncertainty = float(view_error) * 1e-3
        return model
