"""Cameras hung above the arena, and their camera_info YAML files.

World frame: on the floor, origin at the centre of the tracking area, z up. A camera's `yaw` is the
direction, in the world, of its image x axis; its image y axis is then yaw − 90° (the image is the view
from above, not mirrored) and its optical axis points down — tipped by its `tilt`, the rotations (rad)
of the camera about its own image x and then image y axes that a hand-mounted camera has. Pixel
coordinates follow OpenCV: pixel centres at integers.

A camera's calibration file is its camera_info: the lens (camera matrix K, plumb_bob distortion D) of
its raw images, and the rectified pinhole P that image_proc resamples them into, the image the
tracker sees.
"""
import math
import os

import numpy as np
import yaml

from tycho_common.camera_model import CameraModel
from tycho_common.files import write_atomically
from tycho_sim.lens import Lens


class CalibrationFileError(ValueError):
    """A camera_info YAML file that cannot be used."""


def load_camera_info(path):
    """The camera_info YAML at `path` (the layout camera_calibration writes) as a dict with keys
    camera_name, width, height, distortion_model, D (list), K (9), R (9), P (12)."""
    try:
        with open(path) as stream:
            doc = yaml.safe_load(stream)
        info = {
            'camera_name': str(doc.get('camera_name', '')),
            'width': int(doc['image_width']),
            'height': int(doc['image_height']),
            'distortion_model': str(doc.get('distortion_model', 'plumb_bob')),
            'D': [float(v) for v in doc['distortion_coefficients']['data']],
            'K': [float(v) for v in doc['camera_matrix']['data']],
            'R': [float(v) for v in doc['rectification_matrix']['data']],
            'P': [float(v) for v in doc['projection_matrix']['data']],
        }
    except (OSError, yaml.YAMLError, KeyError, TypeError, ValueError, AttributeError) as error:
        raise CalibrationFileError('camera calibration file %s is unreadable or incomplete (%s); '
                                   'it must be a camera_calibration YAML' % (path, error))
    if (len(info['K']), len(info['R']), len(info['P'])) != (9, 9, 12):
        raise CalibrationFileError('camera calibration file %s: camera_matrix, rectification_matrix '
                                   'and projection_matrix need 9, 9 and 12 values' % path)
    return info


def camera_info_yaml(info):
    """`info` (as returned by load_camera_info) written in camera_calibration's YAML layout."""
    def matrix(rows, cols, data):
        return {'rows': rows, 'cols': cols, 'data': [float(v) for v in data]}
    doc = {
        'image_width': info['width'],
        'image_height': info['height'],
        'camera_name': info['camera_name'],
        'camera_matrix': matrix(3, 3, info['K']),
        'distortion_model': info['distortion_model'],
        'distortion_coefficients': matrix(1, len(info['D']), info['D']),
        'rectification_matrix': matrix(3, 3, info['R']),
        'projection_matrix': matrix(3, 4, info['P']),
    }
    return yaml.safe_dump(doc, default_flow_style=None, sort_keys=False)


def scaled_camera_info(info, width, height):
    """`info` for the same camera delivering `width` × `height` images (uniform scaling only)."""
    if (width, height) == (info['width'], info['height']):
        return dict(info)
    scale = width / float(info['width'])
    if abs(info['height'] * scale - height) > 1.0:
        raise ValueError('resolution %dx%d does not have the aspect ratio of the calibrated %dx%d'
                         % (width, height, info['width'], info['height']))

    def rescale(matrix, cols):
        out = list(matrix)
        for row in (0, 1):
            out[row * cols + 0] *= scale
            out[row * cols + 1] *= scale
            # Pixel centres sit at integers: the image edge is at −0.5.
            out[row * cols + 2] = (out[row * cols + 2] + 0.5) * scale - 0.5
        return out

    scaled = dict(info, width=int(width), height=int(height))
    scaled['K'] = rescale(info['K'], 3)
    scaled['P'] = rescale(info['P'], 4)
    return scaled


def _about_x(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _about_y(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


class Camera(object):
    """A camera at `position` looking down, turned by `yaw` and tipped by `tilt`: its lens (K, D)
    makes the raw image, its rectified pinhole P (square pixels) the image that the tracker sees."""

    def __init__(self, name, info, position, yaw, tilt=(0.0, 0.0)):
        fx, cx, fy, cy = info['P'][0], info['P'][2], info['P'][5], info['P'][6]
        if abs(fx - fy) > 1e-9 * fx:
            raise ValueError('camera %s: fx and fy of the projection matrix differ; the simulated arena needs '
                             'square pixels' % name)
        if any(abs(v - e) > 1e-12 for v, e in zip(info['R'], (1, 0, 0, 0, 1, 0, 0, 0, 1))):
            raise ValueError('camera %s: a simulated camera\'s rectification matrix must be the identity' % name)
        self.name = name
        self.info = info
        self.width, self.height = info['width'], info['height']
        self.focal, self.cx, self.cy = fx, cx, cy
        #: 3 × 3 pinhole matrix of the rectified image (P's left part).
        self.rectified_matrix = np.array([[fx, 0.0, cx], [0.0, fx, cy], [0.0, 0.0, 1.0]])
        self.lens = Lens(info['K'], info['D'], (self.width, self.height))
        self.position = np.asarray(position, np.float64)
        self.yaw = float(yaw)
        self.tilt = (float(tilt[0]), float(tilt[1]))
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        straight_down = np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]])
        # Rows: the camera's x, y, z axes in world coordinates (tipped about its own axes).
        self.rotation = (_about_x(self.tilt[0]) @ _about_y(self.tilt[1])).T @ straight_down

    def moved(self, offset):
        """This camera moved by `offset` (dx, dy, dz, dyaw, dtilt_x, dtilt_y) of its layout pose."""
        dx, dy, dz, dyaw, dtx, dty = offset
        return Camera(self.name, self.info, self.position + (dx, dy, dz), self.yaw + dyaw,
                      (self.tilt[0] + dtx, self.tilt[1] + dty))

    def project(self, points):
        """Rectified pixel coordinates (…, 2) of world points (…, 3)."""
        rel = (np.asarray(points, np.float64) - self.position) @ self.rotation.T
        return np.stack([self.focal * rel[..., 0] / rel[..., 2] + self.cx,
                         self.focal * rel[..., 1] / rel[..., 2] + self.cy], axis=-1)

    def project_raw(self, points):
        """Raw (distorted) pixel coordinates (…, 2) of world points (…, 3)."""
        return self.raw_of_camera_points((np.asarray(points, np.float64) - self.position) @ self.rotation.T)

    def raw_of_camera_points(self, points):
        """Raw (distorted) pixel coordinates (…, 2) of points (…, 3) in the camera's frame (x right, y
        down, z along the optical axis)."""
        points = np.asarray(points, np.float64)
        K = self.lens.K
        ideal = np.stack([K[0, 0] * points[..., 0] / points[..., 2] + K[0, 2],
                          K[1, 1] * points[..., 1] / points[..., 2] + K[1, 2]], axis=-1)
        return self.lens.raw_from_ideal(ideal)

    def metres_per_pixel(self, height):
        """Ground sampling distance of the rectified image on the horizontal plane at `height`, at the
        image centre (a tilted camera's varies by a few per cent across its view)."""
        return (self.position[2] - height) / self.focal / -self.rotation[2, 2]

    def plane_homography(self, height, matrix):
        """3 × 3 H with pixel ~ H · (x, y, 1) for world points on the plane z = `height`, in the
        pinhole image of camera `matrix` (3 × 3: P's for rectified pixels, K for the lens's ideal ones)."""
        # Camera coordinates of (x, y, height): x · r_x + y · r_y + (height · r_z − R · position).
        R = self.rotation
        columns = np.column_stack([R[:, 0], R[:, 1], R[:, 2] * height - R @ self.position])
        H = np.asarray(matrix, np.float64) @ columns
        return H / H[2, 2]

    def world_to_pixel_homography(self, height):
        """plane_homography of the rectified image."""
        return self.plane_homography(height, self.rectified_matrix)

    def unproject(self, pixels, height):
        """World points (…, 3) on the plane z = `height` seen at rectified `pixels` (…, 2)."""
        pixels = np.asarray(pixels, np.float64)
        xy = apply_homography(np.linalg.inv(self.world_to_pixel_homography(height)), pixels)
        return np.concatenate([xy, np.full(xy.shape[:-1] + (1,), float(height))], axis=-1)

    def model_in_arena(self, arena_origin, tag_height):
        """The CameraModel a perfect calibration finds: this camera's rectified pinhole and pose in
        the arena frame of a board at `arena_origin` (x, y, yaw in the world)."""
        ox, oy, oyaw = arena_origin
        c, s = math.cos(oyaw), math.sin(oyaw)
        arena_to_world = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        rotation = self.rotation @ arena_to_world
        translation = self.rotation @ (np.array([ox, oy, 0.0]) - self.position)
        return CameraModel(self.rectified_matrix, rotation, translation, (self.width, self.height), tag_height)

    def sees(self, pixels, margin=0.0):
        """Whether every pixel of `pixels` (…, 2) lies inside the image, `margin` px from the edge."""
        pixels = np.asarray(pixels)
        lo, hi_x, hi_y = -0.5 + margin, self.width - 0.5 - margin, self.height - 0.5 - margin
        return bool(np.all((pixels[..., 0] >= lo) & (pixels[..., 0] <= hi_x)
                           & (pixels[..., 1] >= lo) & (pixels[..., 1] <= hi_y)))


def apply_homography(H, points):
    """H (3 × 3) applied to points (…, 2)."""
    points = np.asarray(points, np.float64)
    mapped = points @ H[:, :2].T + H[:, 2]
    return mapped[..., :2] / mapped[..., 2:]


def uncalibrated_camera_info(name, width, height):
    """The camera_info of a camera without a calibration, as camera drivers publish it: every matrix
    zero (image_proc then does not rectify)."""
    return {'camera_name': name, 'width': int(width), 'height': int(height), 'distortion_model': '',
            'D': [], 'K': [0.0] * 9, 'R': [0.0] * 9, 'P': [0.0] * 12}


def camera_info_problem(info, width, height):
    """Why `info` (a load_camera_info dict) cannot be a calibration of a `width` × `height` camera, or
    None: the size, the matrices' lengths, finite values, positive focal lengths, plumb_bob's 5 (or 8,
    rational) coefficients."""
    if (info['width'], info['height']) != (width, height):
        return 'a calibration of %d × %d images for a camera of %d × %d' % (info['width'], info['height'],
                                                                            width, height)
    if (len(info['K']), len(info['R']), len(info['P'])) != (9, 9, 12):
        return 'K, R and P need 9, 9 and 12 values'
    values = list(info['K']) + list(info['R']) + list(info['P']) + list(info['D'])
    if not all(math.isfinite(v) for v in values):
        return 'a value that is not a finite number'
    if not (info['K'][0] > 0 and info['K'][4] > 0 and info['P'][0] > 0 and info['P'][5] > 0):
        return 'focal lengths must be positive (fx %g, fy %g in K)' % (info['K'][0], info['K'][4])
    lengths = {'plumb_bob': (5,), 'rational_polynomial': (8,)}
    if len(info['D']) not in lengths.get(info['distortion_model'], ()):
        return 'distortion model %r with %d coefficients (plumb_bob has 5, rational_polynomial 8)' % (
            info['distortion_model'], len(info['D']))
    return None


class CameraInfoStore(object):
    """The camera_info a simulated camera publishes, and where set_camera_info stores a new one, as a
    driver's camera_info_manager does: `directory`/<camera>_calibration.yaml. Without a directory the
    camera publishes its lens's truth (a perfectly calibrated camera) and refuses to be calibrated."""

    def __init__(self, camera, directory=''):
        self.camera, self.directory = camera, directory
        self.path = os.path.join(directory, '%s_calibration.yaml' % camera.name) if directory else ''
        self.loaded_from = ''
        if not directory:
            self.info = camera.info
        elif os.path.exists(self.path):
            self.info = load_camera_info(self.path)
            self.loaded_from = self.path
        else:
            self.info = uncalibrated_camera_info(camera.name, camera.width, camera.height)

    @property
    def calibrated(self):
        return self.info['K'][0] > 0

    def store(self, info):
        """(success, status message) of making `info` this camera's calibration."""
        if not self.directory:
            return False, ('%s: the simulator was started without ~camera_info_dir: it publishes its lens as '
                           'it is and keeps no calibration' % self.camera.name)
        info = dict(info, camera_name=self.camera.name)
        problem = camera_info_problem(info, self.camera.width, self.camera.height)
        if problem:
            return False, '%s: calibration refused: %s' % (self.camera.name, problem)
        try:
            write_atomically(self.path, camera_info_yaml(info))
        except OSError as error:
            return False, '%s: cannot write %s: %s' % (self.camera.name, self.path, error)
        self.info = info
        return True, 'stored in %s' % self.path
