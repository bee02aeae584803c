"""The simulated arena as one object: camera layout, scene, renderers and ground truth."""
import math
import os

import cv2
import numpy as np
import yaml

from tycho_common.arena import ArenaError, load_arena, transformer_calibration_name
from tycho_common.board import CALIBRATION_TAG_IDS, board_tag_positions
from tycho_common.files import write_atomically
from tycho_common.paths import package_dir
from tycho_sim.bumps import STEP, camera_offset
from tycho_sim.camera import Camera, load_camera_info, scaled_camera_info
from tycho_sim.checkerboard import CheckerboardRenderer, CheckerboardTour
from tycho_sim.lens import Rectifier
from tycho_sim.render import PRESETS, CameraRenderer
from tycho_sim.world import DEFAULT_BOARD_POSE, TAG_HEIGHT, arena_to_world, build_scene

CONFIG_DIR = os.path.join(package_dir('tycho_sim', __file__), 'config')


def load_layout(path=None, resolution=None):
    """(area_size, [Camera]) of the arena description at `path` (tycho_common.arena; default: the
    shipped one): each camera as its `sim` block places it, with its lens.

    resolution: optional (width, height) of the simulated images (same aspect ratio as calibrated).
    """
    arena = load_arena(path)
    cameras = []
    for entry in arena.cameras:
        if entry.sim is None:
            raise ArenaError('arena description %s: camera %s has no sim block: the simulator cannot place it'
                             % (arena.path, entry.name))
        info = load_camera_info(entry.sim.lens)
        if resolution is not None:
            info = scaled_camera_info(info, *resolution)
        cameras.append(Camera(entry.name, info, entry.sim.position, entry.sim.yaw, entry.sim.tilt))
    return arena.area_size, cameras


def transformer_calibration_for(camera, arena_origin=(0.0, 0.0, 0.0)):
    """The transformer parameters (x_offset, y_offset, angular_offset, scale_factor) that a perfect
    board calibration gives `camera`, in the transformer's convention: the similarity from the arena
    frame at tag height to the pixels that fits the board's nine tag centres (the board at
    `arena_origin`). Exact everywhere for a camera that looks straight down; for a tilted one only a
    similarity's best, at the board."""
    board = np.array([board_tag_positions()[i] for i in CALIBRATION_TAG_IDS])
    world = np.array([arena_to_world(x, y, 0.0, arena_origin)[:2] for x, y in board])
    pixels = camera.project(np.column_stack([world, np.full(len(world), TAG_HEIGHT)]))
    # (−u, v) ≈ offset + (1 / scale) · R(angle) · arena_xy, least squares (as the calibrator fits).
    q, p = pixels * (-1.0, 1.0), board
    pc, qc = p - p.mean(axis=0), q - q.mean(axis=0)
    angle = math.atan2(np.sum(pc[:, 0] * qc[:, 1] - pc[:, 1] * qc[:, 0]), np.sum(pc * qc))
    c, s = math.cos(angle), math.sin(angle)
    turn = np.array([[c, -s], [s, c]])
    pixels_per_metre = np.sum(qc * (pc @ turn.T)) / np.sum(pc * pc)
    offset = q.mean(axis=0) - pixels_per_metre * (turn @ p.mean(axis=0))
    return {'x_offset': float(offset[0]), 'y_offset': float(offset[1]), 'angular_offset': angle,
            'scale_factor': 1.0 / pixels_per_metre}


def calibration_values(camera, arena_origin):
    """The transformer calibration file's keys for `camera` calibrated perfectly on a board at
    `arena_origin`: the similarity and the camera_pose."""
    values = {key: float(value) for key, value in transformer_calibration_for(camera, arena_origin).items()}
    values['camera_pose'] = camera.model_in_arena(arena_origin, TAG_HEIGHT).to_values()
    return values


def write_true_calibrations(directory, arena_path=None, arena_origin=DEFAULT_BOARD_POSE):
    """Writes the calibration file of every camera of the arena description at `arena_path` (default:
    the shipped one) as a perfect board calibration at `arena_origin` would (calibration_values),
    each <name>_transformer.yaml in `directory`: the fusion judged without calibration errors."""
    for camera in load_layout(arena_path)[1]:
        text = ('# Tycho transformer calibration: the simulated camera\'s true pose (tycho_sim), the board at '
                '%s.\n' % list(arena_origin)) + yaml.safe_dump(calibration_values(camera, arena_origin),
                                                               default_flow_style=None, sort_keys=False)
        write_atomically(os.path.join(directory, transformer_calibration_name(camera.name)), text)


class Arena(object):
    """Scene + cameras + renderers. `step()` advances by `dt`, `render()` films all cameras.
    camera_output: 'raw' (what a camera driver sends: tycho_sim.lens) or 'rectified' (what image_proc
    makes of it, drawn directly: cheaper, for unit-level runs). checkerboard_camera: with scenario
    checkerboard, the camera whose view the board tours ('' : every camera's in turn)."""

    def __init__(self, scenario='robots', robot_ids=tuple(range(20)), seed=0, realism='default',
                 arena_file=None, resolution=None, arena_origin=(0.0, 0.0, 0.0), camera_output='raw',
                 checkerboard_camera='', bumps=()):
        if isinstance(realism, str):
            if realism not in PRESETS:
                raise ValueError('unknown realism preset %r (one of %s)' % (realism, ', '.join(PRESETS)))
            realism = PRESETS[realism]
        self.area_size, self.cameras = load_layout(arena_file, resolution)
        self.mounted = list(self.cameras)        # where the layout hangs them, before any bump
        self.bumps = list(bumps)
        self.offsets = np.zeros((len(self.cameras), 6))
        if scenario == 'checkerboard':
            self.scene = CheckerboardTour(self.cameras, seed, checkerboard_camera)
            renderer = CheckerboardRenderer
        else:
            self.scene = build_scene(scenario, self.area_size, list(robot_ids), seed, arena_origin, self.cameras)
            renderer = CameraRenderer
        self.renderers = [renderer(cam, realism, seed * 1000 + i, output=camera_output)
                          for i, cam in enumerate(self.cameras)]
        self.frame = 0
        self._rectifiers = None

    @property
    def time(self):
        return self.scene.time

    def step(self, dt):
        self.scene.step(dt)
        self.frame += 1
        self._move_bumped(self.scene.time)

    def _move_bumped(self, time):
        """Moves each bumped camera to where its bumps have it at `time` (in steps of at most STEP)."""
        for k, mounted in enumerate(self.mounted):
            offset = camera_offset(self.bumps, k, time)
            if np.any(np.abs(offset - self.offsets[k]) > STEP):
                self.offsets[k] = offset
                self.cameras[k] = mounted.moved(offset)
                self.renderers[k].move_to(self.cameras[k])

    def render(self):
        """One image per camera as it sends it (camera_output: raw bayer_rggb8 or rectified bgr8), in
        camera order: frame `self.frame` (the steps taken)."""
        return [renderer.render(self.scene, self.frame) for renderer in self.renderers]

    def tracked_images(self, frames):
        """The grey rectified image each tracker reads of `frames` (render's): image_proc's image_rect
        of a raw frame (tycho_sim.lens.Rectifier), or the rectified frame in grey."""
        if self.renderers[0].raw:
            if self._rectifiers is None:
                self._rectifiers = [Rectifier(camera.info) for camera in self.cameras]
            return [rectifier.mono(frame) for rectifier, frame in zip(self._rectifiers, frames)]
        return [cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY) for frame in frames]

    def ground_truth(self):
        return self.scene.ground_truth(self.cameras)
