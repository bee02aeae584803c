"""The intrinsic calibration scenario (`~scenario checkerboard`): the checkerboard camera_calibration is
run with (8 × 6 inner corners, 0.108 m squares) carried through each camera's view in turn, near and
far, tilted every way, held still a moment at each pose, as a person does it.

Poses are drawn per camera in its own frame (x right, y down, z along the optical axis) so that the
whole board stays inside its raw image; the board is a plane in the world, so the other cameras see
it too where it is in their view. Drawn exactly: every sub-sample of a sent pixel is traced through
the lens (tycho_sim.lens) onto the board's plane.
"""
import math

import cv2
import numpy as np

from tycho_sim.lens import mosaic, subsamples

INNER_CORNERS = (8, 6)       # columns, rows: cameracalibrator.py --size 8x6
SQUARE = 0.108               # m: --square 0.108
MARGIN = 0.5 * SQUARE        # white border around the squares
HOLD = 0.2                   # s the board stays at each pose
POSES_PER_CAMERA = 48
NEAR = (0.9, 1.3)            # m from the camera: every third pose, the board filling much of the view
FAR = (1.3, 2.2)             # m: the others
TILT = math.radians(40.0)    # largest turn of the board about its own x or y axis
SUPERSAMPLE = 2              # sub-samples per pixel and axis
EDGE_MARGIN = 25.0           # px: the board's outline stays this far inside the raw image
WHITE, BLACK, FLOOR = 0.85, 0.08, 0.45    # albedos


def board_outline():
    """(4, 2) corners (m) of the board, white border included, in its own plane, centred."""
    half = np.array([(INNER_CORNERS[0] + 1) * SQUARE / 2 + MARGIN, (INNER_CORNERS[1] + 1) * SQUARE / 2 + MARGIN])
    return np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * half


def board_albedo(a, b):
    """Albedo of the board's plane at (a, b) (m, board-centred; arrays), NaN off the board."""
    columns, rows = INNER_CORNERS[0] + 1, INNER_CORNERS[1] + 1
    ia = np.floor(a / SQUARE + columns / 2.0)
    ib = np.floor(b / SQUARE + rows / 2.0)
    squares = (ia >= 0) & (ia < columns) & (ib >= 0) & (ib < rows)
    half = board_outline()[2]
    on_board = (np.abs(a) <= half[0]) & (np.abs(b) <= half[1])
    value = np.where(squares & ((ia + ib) % 2 == 0), BLACK, WHITE)
    return np.where(on_board, value, np.nan)


def _rotation(about_x, about_y, about_z):
    cx, sx, cy, sy, cz, sz = (math.cos(about_x), math.sin(about_x), math.cos(about_y), math.sin(about_y),
                              math.cos(about_z), math.sin(about_z))
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


def project_board(camera, rotation, translation, points):
    """Raw pixels (n, 2) of board-plane `points` (n, 2) for the board at (rotation, translation) in the
    camera's frame, and their depths (n,)."""
    cam = np.asarray(points, np.float64) @ rotation[:, :2].T + translation
    return camera.raw_of_camera_points(cam), cam[:, 2]


def camera_poses(camera, seed, count=POSES_PER_CAMERA):
    """[(rotation 3 × 3, translation 3)] board poses in `camera`'s frame, each wholly inside its raw
    image: every third one near, nearly facing the camera, towards the middle of the view; the others
    further, tilted up to TILT, their centres spread over the view on a jittered 4 × 4 grid."""
    rng = np.random.default_rng((seed, sum(map(ord, camera.name))))
    K = camera.lens.K
    poses = []
    attempts = 0
    while len(poses) < count:
        attempts += 1
        if attempts > 500 * count:
            raise RuntimeError('no board poses fit in the view of %s' % camera.name)
        k = len(poses)
        if k % 3 == 0:
            u, v = rng.uniform(0.3, 0.7, 2)
            depth, tilt = rng.uniform(*NEAR), 0.15
        else:
            cell = (k * 7) % 16                      # the grid's cells in a scattered order
            u = (cell % 4 + rng.uniform(0.1, 0.9)) / 4.0
            v = (cell // 4 + rng.uniform(0.1, 0.9)) / 4.0
            depth, tilt = rng.uniform(*FAR), TILT
        rotation = _rotation(rng.uniform(-tilt, tilt), rng.uniform(-tilt, tilt), rng.uniform(-0.3, 0.3))
        centre = np.array([(u * camera.width - K[0, 2]) / K[0, 0], (v * camera.height - K[1, 2]) / K[1, 1], 1.0])
        translation = centre * depth
        pixels, depths = project_board(camera, rotation, translation, board_outline())
        inside = np.all((pixels >= EDGE_MARGIN) & (pixels <= (camera.width - 1 - EDGE_MARGIN,
                                                               camera.height - 1 - EDGE_MARGIN)))
        if inside and np.all(depths > 0.3):
            poses.append((rotation, translation))
    return poses


class CheckerboardTour(object):
    """The board's path: POSES_PER_CAMERA poses in camera 0's view, HOLD s each, then camera 1's, …,
    then again with new poses (a person does not repeat the same ones); only `only`'s (a camera name)
    if given. A scene for the renderers: no robots, no ground truth."""

    bodies = ()

    def __init__(self, cameras, seed=0, only=''):
        names = [camera.name for camera in cameras]
        if only and only not in names:
            raise ValueError('checkerboard camera %r is not in the layout (%s)' % (only, ', '.join(names)))
        self.cameras = [camera for camera in cameras if not only or camera.name == only]
        self.seed = seed
        self.time = 0.0
        self._round, self._poses = None, []

    def step(self, dt):
        self.time += dt

    def world_poses(self, round_index):
        """The board's poses (rotation, translation) in the world in tour `round_index`."""
        if round_index != self._round:
            self._poses = []
            for camera in self.cameras:
                for rotation, translation in camera_poses(camera, self.seed * 1000 + round_index):
                    # camera frame → world: the rows of camera.rotation are the camera's axes in the world.
                    self._poses.append((camera.rotation.T @ rotation,
                                        camera.position + camera.rotation.T @ translation))
            self._round = round_index
        return self._poses

    def board_in(self, camera):
        """(rotation, translation) of the board now, in `camera`'s frame."""
        step = int(math.floor(self.time / HOLD + 1e-9))
        per_round = POSES_PER_CAMERA * len(self.cameras)
        rotation, translation = self.world_poses(step // per_round)[step % per_round]
        return camera.rotation @ rotation, camera.rotation @ (translation - camera.position)

    def ground_truth(self, cameras):
        return []


class CheckerboardRenderer(object):
    """Draws a CheckerboardTour as `camera` sends it (`output` raw: bayer_rggb8 through the lens;
    rectified: bgr8 in the pinhole P), on a plain floor, with the realism preset's defocus and noise."""

    def __init__(self, camera, realism, seed, output='raw'):
        self.camera, self.realism, self.seed = camera, realism, seed
        self.raw = output == 'raw'
        self.encoding = 'bayer_rggb8' if self.raw else 'bgr8'
        w, h = camera.width, camera.height
        self.pinhole = camera.lens.K if self.raw else camera.rectified_matrix
        # Where each sub-sample of each sent pixel lies in the pinhole picture: one (h·w, 1, 2) array
        # per sub-sample offset.
        maps = np.dstack(camera.lens.ideal_maps()) if self.raw else None
        grid = subsamples(maps, (0, 0, w, h), SUPERSAMPLE).reshape(h, SUPERSAMPLE, w, SUPERSAMPLE, 2)
        self.samples = [np.ascontiguousarray(grid[:, j, :, i]).reshape(-1, 1, 2)
                        for j in range(SUPERSAMPLE) for i in range(SUPERSAMPLE)]

    def render(self, scene, frame_index, extra_bodies=()):
        camera, fx = self.camera, self.realism
        h, w = camera.height, camera.width
        rotation, translation = scene.board_in(camera)
        picture = np.full((h, w), FLOOR, np.float32)
        pixels, depths = project_board(camera, rotation, translation, board_outline())
        visible = (np.all(depths > 0.05) and pixels[:, 0].max() >= 0 and pixels[:, 1].max() >= 0
                   and pixels[:, 0].min() < w and pixels[:, 1].min() < h)
        if visible:
            plane = self.pinhole @ np.column_stack([rotation[:, 0], rotation[:, 1], translation])
            to_board = np.linalg.inv(plane)
            total = np.zeros(h * w, np.float32)
            for points in self.samples:
                ab = cv2.perspectiveTransform(points, to_board).reshape(-1, 2)
                albedo = board_albedo(ab[:, 0], ab[:, 1])
                total += np.where(np.isnan(albedo), FLOOR, albedo).astype(np.float32)
            picture = (total / len(self.samples)).reshape(h, w)
        picture *= 255.0
        if fx.defocus_sigma > 0:
            picture = cv2.GaussianBlur(picture, (0, 0), fx.defocus_sigma)
        if fx.noise_sigma > 0:
            picture += np.random.default_rng((self.seed, frame_index)).normal(0.0, fx.noise_sigma, picture.shape)
        grey = np.clip(picture + 0.5, 0, 255).astype(np.uint8)
        colour = cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR)
        return mosaic(colour) if self.raw else colour
