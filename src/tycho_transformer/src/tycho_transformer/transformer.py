"""What a transformer does with one camera's frames, without ROS: its parameters, the calibration it
maps with, and each frame's published tag poses. The transformer node runs it on live frames, the
re-processing of a recorded experiment (tycho_recorder.reprocess) on a bag's."""
import collections

import numpy as np

from tycho_common import aruco
from tycho_common.checks import STAMP_PARAMS
from tycho_common.health import DIAGNOSTIC_PARAMS
from tycho_common.params import Param, non_negative, one_of
from tycho_transformer.calibration import camera_of
from tycho_transformer.camera import IMAGE_SIZE_PARAMS
from tycho_transformer.confirmation import CONFIRMATION_PARAMS, IdConfirmation
from tycho_transformer.transform import (NOISE_SECONDS, SUBPIXEL_CORNERS_PARAM, YAW_ESTIMATES, CameraGeometry,
                                         CornerNoise, frame_poses)

TRANSFORMER_PARAMS = (
    Param('dictionary', aruco.DEFAULT_DICTIONARY, str, 'ArUco dictionary: one odom topic per tag ID'),
    Param('calibration_file', '', str, 'the calibration YAML (camera_pose and the four similarity keys); '
          'empty: tycho_transformer/config/<namespace>_transformer.yaml'),
    Param('use_camera_pose', True, bool, 'false: map pixels with the original\'s similarity even where the file '
          'has the camera\'s pose'),
    Param('tag_height', 0.0, float, 'm above the floor of the robots\' tags; 0: the calibration board\'s height '
          '(the file\'s camera_pose.tag_height)', non_negative),
    Param('camera_frame', '', str, 'the camera\'s optical frame in tf (its images\' frame_id); empty: the '
          'namespace\'s last name (camera_0)'),
    Param('yaw_estimate', 'top_edge', str, 'top_edge: direction corner 0 → 1 (the original); square_fit: '
          'the same direction from all four edges, half the noise', one_of(*YAW_ESTIMATES)),
    SUBPIXEL_CORNERS_PARAM,
    Param('corner_sigma', 0.0, float, 'px, standard deviation of a corner, from which the published covariances '
          'follow with the calibration; 0: measured from the markers\' shapes over the last %g s of frames '
          '(whole-pixel corners add their rounding to a fixed one)' % NOISE_SECONDS, non_negative),
) + CONFIRMATION_PARAMS + IMAGE_SIZE_PARAMS + STAMP_PARAMS + DIAGNOSTIC_PARAMS
#: The transformer's parameters that re-processing takes from its launch file (the rest are defaults).
PROCESSING_PARAMS = ('use_camera_pose', 'tag_height', 'yaw_estimate', 'subpixel_corners', 'corner_sigma',
                     'dictionary') + tuple(p.name for p in CONFIRMATION_PARAMS)


def keys_in_force(values, overrides, use_camera_pose):
    """The calibration keys a transformer maps with: the file's `values` with `overrides` (private
    parameters of the same names) over them; without camera_pose when there are overrides or
    use_camera_pose is false (the similarity is then used)."""
    if overrides:
        values = dict(values, **overrides)
    if overrides or not use_camera_pose:
        values = {key: value for key, value in values.items() if key != 'camera_pose'}
    return values


def camera_geometry(values, source, params):
    """The CameraGeometry of the calibration keys `values` (read from `source`); CalibrationError
    naming `source` and the fix when they are unusable."""
    camera, description = camera_of(values, source, params['use_camera_pose'], params['tag_height'] or None)
    return CameraGeometry(camera, description, params['marker_size'], params['yaw_estimate'])


FramePoses = collections.namedtuple('FramePoses', 'poses held problems planar covariance')
FramePoses.__doc__ = """What a transformer publishes of one frame: poses [TagPose], how many were held
back unconfirmed, [Problem], and the covariance of each pose: planar (9: x, y, yaw) and full (36)."""


class FrameTransformer(object):
    """One camera's decoded frames, in the order they come, → the tag poses its transformer publishes,
    with the covariance its corner noise (measured over the frames, CornerNoise) gives. `geometry` may
    be replaced between frames (a new calibration); ParameterError or ValueError for unusable parameters."""

    def __init__(self, params, geometry):
        self.geometry = geometry
        self.yaw_estimate = params['yaw_estimate']
        self.dictionary_size = aruco.dictionary_size(aruco.get_dictionary(params['dictionary']))
        self.tag_size = (params['marker_size'], params['size_tolerance'])
        self.confirmation = IdConfirmation.from_params(params)
        self.noise = CornerNoise.from_params(params)

    def checked_poses(self, frame, image_size, geometry=None):
        """(poses, problems) of a PositionsFrame: the tag poses that pass every check of one frame,
        before the confirmation across frames."""
        return frame_poses(frame, (geometry or self.geometry).camera, self.dictionary_size, image_size,
                           self.yaw_estimate, self.tag_size)

    def poses(self, frame, image_size):
        """FramePoses of a PositionsFrame from an image of `image_size` (width, height)."""
        geometry = self.geometry     # one calibration for the whole frame, whatever replaces it meanwhile
        poses, problems = self.checked_poses(frame, image_size, geometry)
        stamp = frame.secs + frame.nsecs / 1e9
        # The markers that became poses: their IDs are unique in the frame.
        self.noise.add(stamp, frame.corners[np.isin(frame.ids, [p.tag_id for p in poses])])
        confirmed, unconfirmed = self.confirmation.plausible(poses, stamp)
        planar, covariance = geometry.covariances(self.noise.sigma)
        return FramePoses(confirmed, len(poses) - len(confirmed), problems + unconfirmed, planar, covariance)
