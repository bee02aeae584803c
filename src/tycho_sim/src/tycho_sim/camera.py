"""Pinhole cameras that look straight down on the arena, and their camera_info YAML files.

World frame: on the floor, origin at the centre of the tracking area, z up. A camera's `yaw` is the
direction, in the world, of its image x axis; its image y axis is then yaw − 90° (the image is the view
from above, not mirrored) and its optical axis points straight down. Pixel coordinates follow OpenCV:
pixel centres at integers.
"""
import math

import numpy as np
import yaml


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


class Camera(object):
    """A rectified pinhole camera (projection matrix P) looking straight down from `position`."""

    def __init__(self, name, info, position, yaw):
        fx, cx, fy, cy = info['P'][0], info['P'][2], info['P'][5], info['P'][6]
        if abs(fx - fy) > 1e-9 * fx:
            raise ValueError('camera %s: fx and fy differ; the simulated arena needs square pixels' % name)
        self.name = name
        self.info = info
        self.width, self.height = info['width'], info['height']
        self.focal, self.cx, self.cy = fx, cx, cy
        self.position = np.asarray(position, np.float64)
        self.yaw = float(yaw)
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        # Rows: the camera's x, y, z axes in world coordinates.
        self.rotation = np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]])

    def project(self, points):
        """Pixel coordinates (…, 2) of world points (…, 3)."""
        rel = (np.asarray(points, np.float64) - self.position) @ self.rotation.T
        return np.stack([self.focal * rel[..., 0] / rel[..., 2] + self.cx,
                         self.focal * rel[..., 1] / rel[..., 2] + self.cy], axis=-1)

    def metres_per_pixel(self, height):
        """Ground sampling distance on the horizontal plane at `height`."""
        return (self.position[2] - height) / self.focal

    def world_to_pixel_affine(self, height):
        """2×3 matrix A with pixel = A · (x, y, 1) for world points on the plane z = `height`.

        Exact, because the image plane is parallel to that plane (a similarity transform).
        """
        k = 1.0 / self.metres_per_pixel(height)
        r = self.rotation[:2, :2] * k
        offset = np.array([self.cx, self.cy]) - r @ self.position[:2]
        return np.hstack([r, offset[:, None]])

    def unproject(self, pixels, height):
        """World points (…, 3) on the plane z = `height` seen at `pixels` (…, 2)."""
        a = self.world_to_pixel_affine(height)
        inverse = np.linalg.inv(a[:, :2])
        xy = (np.asarray(pixels, np.float64) - a[:, 2]) @ inverse.T
        return np.concatenate([xy, np.full(xy.shape[:-1] + (1,), float(height))], axis=-1)

    def sees(self, pixels, margin=0.0):
        """Whether every pixel of `pixels` (…, 2) lies inside the image, `margin` px from the edge."""
        pixels = np.asarray(pixels)
        lo, hi_x, hi_y = -0.5 + margin, self.width - 0.5 - margin, self.height - 0.5 - margin
        return bool(np.all((pixels[..., 0] >= lo) & (pixels[..., 0] <= hi_x)
                           & (pixels[..., 1] >= lo) & (pixels[..., 1] <= hi_y)))
