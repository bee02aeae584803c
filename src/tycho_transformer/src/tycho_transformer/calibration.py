"""Transformer calibration maths: the board seen by a camera → the original's similarity (x_offset,
y_offset, angular_offset, scale_factor, its weaknesses fixed) and, where the camera's intrinsics are
known, the camera's pose in the arena (tycho_transformer.pose_fit).

Similarity: per qualifying frame (all nine board tags present, each once; other tags may be in view),
the nine tag centres in the x-negated image frame q_k are fitted to the ideal board p_k by a
least-squares similarity q ≈ t + (1 / scale) · R(angle) · p: offsets = t (the board centre from all
nine tags), an angle that works for any camera rotation, scale = metres per pixel. Frames are then
averaged (the angle on the circle) and the fit residual is the RMS distance, over every frame and tag,
between the observed centres mapped to the arena and the ideal board.

Camera pose: the board's tag centres where it stood first (the reference: the arena frame), and the
board laid down still at other places of the view, where it is not known (placements), until those
cover the image (PoseSettings.min_cells of a 4 × 3 grid, min_placements in all); the frames while it
is carried are not used.
"""
import collections
import math
import os
import time

import numpy as np
import yaml

from tycho_common.arena import transformer_calibration_name
from tycho_common.camera_model import CameraModel, CameraModelError
from tycho_common.checks import Problem
from tycho_common.paths import package_dir
from tycho_common.board import BOARD_HEIGHT, CALIBRATION_TAG_IDS, GRID_DIM, board_tag_positions
from tycho_transformer.pose_fit import GRID, coverage, fit_camera_pose
from tycho_transformer.transform import Calibration, CalibrationError, arena_from_pixels, calibration_from_values


def calibration_file(namespace, directory=None):
    """Path of the calibration of the camera in `namespace` (e.g. /camera_0):
    <directory>/<ns>_transformer.yaml, by default in tycho_transformer/config."""
    if directory is None:
        directory = os.path.join(package_dir('tycho_transformer', __file__), 'config')
    name = namespace.strip('/').replace('/', '_') or 'camera'
    return os.path.join(directory, transformer_calibration_name(name))


def read_calibration_file(path):
    """(the calibration file's mapping, its source as named in messages): {} for a file that is not
    there or unreadable, the source then saying so."""
    try:
        with open(path) as stream:
            values = yaml.safe_load(stream) or {}
        if not isinstance(values, dict):
            raise ValueError('not a mapping')
        return values, path
    except FileNotFoundError:
        return {}, path + ' (file not found)'
    except (OSError, ValueError, yaml.YAMLError) as error:
        return {}, path + ' (unreadable: %s)' % str(error).replace('\n', ' ')


def camera_of(values, source, use_pose=True, tag_height=None):
    """(the transformer's camera — a CameraModel from the file's camera_pose, or the similarity of its
    four keys —, a line saying which) from a calibration file's mapping `values`; CalibrationError
    naming `source` and the fix for anything unusable. tag_height: the tag plane, if not the board's."""
    similarity = calibration_from_values(values, source)
    pose = values.get('camera_pose')
    if pose is None or not use_pose:
        why = ('no camera_pose in %s' % source) if pose is None else '~use_camera_pose is false'
        return similarity, ('the similarity (%s): exact only for a camera looking straight down; the calibration '
                            'finds the camera\'s pose when its camera_info is calibrated' % why)
    try:
        model = CameraModel.from_values(pose, tag_height)
    except CameraModelError as error:
        raise CalibrationError('transformer calibration: %s in %s; run `roslaunch tycho_launchers '
                               'transformer_calibration.launch` to calibrate the cameras' % (error, source))
    return model, ('the camera model: optical centre at (%.4f, %.4f, %.4f) m, %.2f° off the vertical, tags at %.3f m'
                   % (tuple(model.centre) + (math.degrees(model.off_vertical), model.tag_height)))


def board_centres(frame):
    """({tag id: centre (x', y') in the x-negated image frame}, missing ids) of the board's tags."""
    ids = frame.ids.tolist()
    centres, missing = {}, []
    for tag_id in CALIBRATION_TAG_IDS:
        if ids.count(tag_id) != 1:
            missing.append(tag_id)
            continue
        centre = frame.corners[ids.index(tag_id)].mean(axis=0)
        centres[tag_id] = np.array([-centre[0], centre[1]])
    return centres, missing


def fit_board(centres, grid_dim=GRID_DIM):
    """Calibration of one view of the board ({tag id: x-negated centre}); non-finite values for a
    degenerate view (all centres at one point)."""
    ideal = board_tag_positions(grid_dim)
    return fit_similarity(np.array([ideal[i] for i in CALIBRATION_TAG_IDS]),
                          np.array([centres[i] for i in CALIBRATION_TAG_IDS]))


def fit_similarity(p, q):
    """The Calibration (the original's similarity) that best maps x-negated image points q (n, 2) to
    arena points p (n, 2), by least squares; non-finite values when the q are all one point."""
    p_mean, q_mean = p.mean(axis=0), q.mean(axis=0)
    pc, qc = p - p_mean, q - q_mean
    angle = math.atan2(np.sum(pc[:, 0] * qc[:, 1] - pc[:, 1] * qc[:, 0]), np.sum(pc * qc))
    c, s = math.cos(angle), math.sin(angle)
    rotated = pc @ np.array([[c, -s], [s, c]]).T
    pixels_per_metre = np.sum(qc * rotated) / np.sum(pc * pc)
    offset = q_mean - pixels_per_metre * (np.array([[c, -s], [s, c]]) @ p_mean)
    with np.errstate(divide='ignore'):
        scale = float(np.float64(1.0) / pixels_per_metre)
    return Calibration(float(offset[0]), float(offset[1]), angle, scale)


MIN_BOARD_PIXELS = 20.0   # px: the narrowest the board's 2 × grid_dim may look (1 m/px would be absurd)


def fit_problem(calibration, residual_m, max_residual_m, grid_dim=GRID_DIM):
    """Problem of a fit that is not finite, degenerate (the board smaller than MIN_BOARD_PIXELS, or
    mirrored), or whose residual (m) is not below `max_residual_m`; None for a usable one."""
    if not all(math.isfinite(v) for v in calibration) or not math.isfinite(residual_m):
        return Problem('calibration not finite', 'the fit is not finite (%s, residual %s): the board\'s tags '
                       'are not where a board can be' % (calibration_summary(calibration), residual_m))
    if not 0 < calibration.scale_factor <= 2 * grid_dim / MIN_BOARD_PIXELS:
        return Problem('calibration degenerate', 'the fit is degenerate (%s): the board spans %.1f px, at least '
                       '%g expected' % (calibration_summary(calibration), 2 * grid_dim / calibration.scale_factor
                                        if calibration.scale_factor else 0.0, MIN_BOARD_PIXELS))
    if not residual_m <= max_residual_m:
        return Problem('calibration residual', 'fit residual %.2f mm exceeds max_residual_mm %.2f (%s). Check that '
                       'the board is flat, fully in view and built with grid_dim %.3f m'
                       % (residual_m * 1e3, max_residual_m * 1e3, calibration_summary(calibration), grid_dim))
    return None


def calibration_summary(calibration):
    return ('x_offset %.3f px, y_offset %.3f px, angular_offset %.6f rad (%.3f deg), scale_factor %.6e m/px'
            % (calibration.x_offset, calibration.y_offset, calibration.angular_offset,
               math.degrees(calibration.angular_offset), calibration.scale_factor))


def average(calibrations):
    """Mean of several calibrations, the angle averaged on the circle."""
    angles = np.array([cal.angular_offset for cal in calibrations])
    return Calibration(float(np.mean([cal.x_offset for cal in calibrations])),
                       float(np.mean([cal.y_offset for cal in calibrations])),
                       math.atan2(np.mean(np.sin(angles)), np.mean(np.cos(angles))),
                       float(np.mean([cal.scale_factor for cal in calibrations])))


def residual(calibration, views, grid_dim=GRID_DIM):
    """RMS distance (m) between the views' tag centres mapped to the arena and the ideal board."""
    ideal = board_tag_positions(grid_dim)
    errors = []
    for centres in views:
        for tag_id, flipped in centres.items():
            # Back to image pixels (un-negate x) and through the transformer's own formula.
            arena = arena_from_pixels([-flipped[0], flipped[1]], calibration)
            errors.append(np.hypot(*(arena - ideal[tag_id])))
    return float(np.sqrt(np.mean(np.square(errors))))


PoseSettings = collections.namedtuple('PoseSettings', 'board_height tag_height min_placements min_cells '
                                                    'placement_frames max_reprojection_px max_view_error_mm')
PoseSettings.__doc__ = """How the camera's pose is calibrated: the board's height and the tag plane's
(m above the floor); the placements of the board needed (each `placement_frames` frames still) and the
cells of the 4 × 3 image grid they must cover; the largest RMS reprojection error of the tag centres
(px) and predicted view error (mm, PoseFit.view_error_mm) accepted."""
POSE_DEFAULTS = PoseSettings(board_height=BOARD_HEIGHT, tag_height=BOARD_HEIGHT, min_placements=8, min_cells=8,
                             placement_frames=8, max_reprojection_px=0.3, max_view_error_mm=0.5)
STILL_PX = 1.5             # a board whose tag centres stay this close to where a spell began lies still
REFERENCE_SHIFT_PX = 3.0   # a board farther than this from the reference stands elsewhere


class StillBoard(object):
    """The frames of one spell of the board lying still: its nine tag centres (9, 2) per frame."""

    def __init__(self, centres):
        self.frames = [centres]

    def continues(self, centres):
        return np.abs(centres - self.frames[0]).max() <= STILL_PX

    def mean(self):
        return np.mean(self.frames, axis=0)


class BoardCalibration(object):
    """Collects views of the board until `frames` usable ones are in where it stands first — and, for
    the camera's pose (`set_intrinsics` given a rectified pinhole), the board lying still at other
    places of the view — then gives the calibration. A view whose own fit is not usable (fit_problem)
    is refused, so that one bad frame cannot spoil the average."""

    def __init__(self, frames=30, grid_dim=GRID_DIM, max_residual_m=0.005, pose=None):
        self.frames, self.grid_dim, self.max_residual_m = frames, grid_dim, max_residual_m
        self.pose = pose
        self.views = []             # the reference's views: {tag id: x-negated centre}
        self.reference = []         # the same, as (9, 2) image centres in CALIBRATION_TAG_IDS order
        self.placements = []        # the StillBoard spells elsewhere
        self.cells = np.zeros(GRID[::-1], bool)
        self.matrix, self.size = None, None
        self._still = None
        self._tried = 0             # placements the pose was last fitted with …
        self.uncertain = None       # … and the Problem if that fit was too uncertain to stop there

    def set_intrinsics(self, matrix, size):
        """The rectified pinhole (3 × 3) of the images and their (width, height); None: unknown (an
        uncalibrated camera), the pose is then not calibrated."""
        self.matrix = None if matrix is None else np.asarray(matrix, np.float64).reshape(3, 3)
        self.size = tuple(size)

    @property
    def wants_pose(self):
        return self.pose is not None and self.matrix is not None

    def add(self, frame):
        """(board tag IDs the frame lacks, Problem of a refused view or None). A frame with all nine
        tags, each once, is a view of the board. The first `frames` views of one spell of the board
        lying still (each fitting) are the reference: the arena frame, and the similarity. Once they
        are in, each later spell elsewhere is a placement. (A frame that misses a tag interrupts no
        spell: the detector misses one now and then.)"""
        centres, missing = board_centres(frame)
        if missing:
            return missing, None
        image = np.array([(-centres[i][0], centres[i][1]) for i in CALIBRATION_TAG_IDS])
        continued = self._still is not None and self._still.continues(image)
        if continued:
            self._still.frames.append(image)
        else:
            self._still = StillBoard(image)
        if self.reference_done:
            self._placement(self._still)
            return [], None
        if not continued:
            self.views, self.reference = [], []
        fit = fit_board(centres, self.grid_dim)
        with np.errstate(all='ignore'):
            problem = fit_problem(fit, residual(fit, [centres], self.grid_dim), self.max_residual_m, self.grid_dim)
        if problem is None:
            self.views.append(centres)
            self.reference.append(image)
        return [], problem

    @property
    def reference_done(self):
        return len(self.views) >= self.frames

    def _placement(self, still):
        """A still spell becomes a placement once it is long enough, away from the reference (its
        later frames still count: placements hold the spells)."""
        if (self.wants_pose and len(still.frames) == self.pose.placement_frames
                and np.abs(still.frames[0] - self.reference[0]).max() > REFERENCE_SHIFT_PX):
            self.placements.append(still)
            self.cells |= coverage(still.frames[0], self.size)

    def pose_progress(self):
        """(placements, cells covered, cells needed)."""
        return len(self.placements), int(np.count_nonzero(self.cells)), self.pose.min_cells

    def empty_cells(self):
        """Names of the image's grid cells without a placement (e.g. 'top left')."""
        rows, cols = ('top', 'middle', 'bottom'), ('left', 'centre left', 'centre right', 'right')   # GRID
        return ['%s %s' % (rows[r], cols[c]) for r, c in np.argwhere(~self.cells)]

    @property
    def complete(self):
        """Enough to write: the reference, and with the pose enough placements covering the view for
        a fit as certain as asked (until then every new placement is tried)."""
        if not self.reference_done:
            return False
        if not self.wants_pose:
            return True
        placements, cells, needed = self.pose_progress()
        if placements < self.pose.min_placements or cells < needed:
            return False
        if self._tried != placements:
            self._tried = placements
            fit, self.uncertain = self._pose()
            if self.uncertain is not None and self.uncertain.kind != 'calibration uncertain':
                self.uncertain = None       # another problem: final, result() says it
        return self.uncertain is None

    def result(self):
        """(Calibration, residual in metres, PoseFit or None, Problem or None) of the views collected:
        the Problem says why the result must not be written (the pose's included, when wanted)."""
        if not self.views:
            calibration, residual_m = Calibration(*[float('nan')] * 4), float('nan')
        else:
            calibration = average([fit_board(view, self.grid_dim) for view in self.views])
            with np.errstate(all='ignore'):
                residual_m = residual(calibration, self.views, self.grid_dim)
        problem = fit_problem(calibration, residual_m, self.max_residual_m, self.grid_dim)
        pose = None
        if problem is None and self.wants_pose:
            pose, problem = self._pose()
        return calibration, residual_m, pose, problem

    def _pose(self):
        """(PoseFit or None, Problem or None) of the camera's pose."""
        settings = self.pose
        placements, cells, needed = self.pose_progress()
        if cells < needed or placements < settings.min_placements:
            return None, Problem('calibration coverage', 'the board lay still at %d places of the view (%d needed), '
                                 'in %d of the %d cells of the image (%d needed): the board at one place cannot '
                                 'tell the camera\'s tilt; lay it down for a second at %s too'
                                 % (placements, settings.min_placements, cells, GRID[0] * GRID[1], needed,
                                    ', '.join(self.empty_cells())))
        ideal = board_tag_positions(self.grid_dim)
        local = np.array([ideal[i] for i in CALIBRATION_TAG_IDS])
        points = np.column_stack([local, np.full(len(local), settings.board_height)])
        fit = fit_camera_pose(self.matrix, self.size, settings.board_height, settings.tag_height,
                              np.tile(points, (len(self.reference), 1)), np.concatenate(self.reference),
                              np.array([still.mean() for still in self.placements]), local)
        if fit is None:
            return None, Problem('calibration pose', 'no camera pose explains the board\'s tags')
        wrong = fit.model.problem()
        if wrong:
            return fit, Problem('calibration pose', 'the camera pose found puts %s' % wrong)
        worst = max(fit.reference_px, fit.placements_px)
        if not worst <= settings.max_reprojection_px:
            return fit, Problem('calibration reprojection', 'tag centres reprojected %.2f px RMS off (reference %.2f, '
                                'placements %.2f; max_reprojection_px %.2f): check the camera_info (image_proc\'s '
                                'rectified image?), grid_dim %.3f m and that the board is flat and lay still'
                                % (worst, fit.reference_px, fit.placements_px, settings.max_reprojection_px,
                                   self.grid_dim))
        if not fit.view_error_mm <= settings.max_view_error_mm:
            return fit, Problem('calibration uncertain', 'the pose leaves up to %.2f mm of uncertainty in the view '
                                '(max_view_error_mm %.2f): lay the board down at more places, also at %s'
                                % (fit.view_error_mm, settings.max_view_error_mm, ', '.join(self.empty_cells())
                                   or 'the image corners'))
        return fit, None


def rectified_pinhole(projection):
    """The 3 × 3 pinhole of a camera_info's P (12 numbers) — the image image_proc rectifies into —, or
    None for an uncalibrated camera (P zero) or a P that is no pinhole."""
    P = np.asarray(projection, np.float64).reshape(3, 4)
    matrix = P[:, :3]
    if not (np.all(np.isfinite(P)) and matrix[0, 0] > 0 and matrix[1, 1] > 0 and np.allclose(matrix[2], (0, 0, 1))):
        return None
    return matrix.copy()


def pose_summary(fit):
    """One line of a PoseFit: where the camera is, and how well it fits."""
    return ('optical centre (%.4f, %.4f, %.4f) m, %.3f° off the vertical; tag centres reprojected %.3f px RMS at the '
            'reference (%.2f mm), %.3f px at %d placements; uncertainty in the view up to %.2f mm'
            % (tuple(fit.model.centre) + (math.degrees(fit.model.off_vertical), fit.reference_px, fit.reference_mm,
                                          fit.placements_px, fit.placements, fit.view_error_mm)))


def calibration_yaml(calibration, residual_m, frames, pose=None, origin=None):
    """The calibration file's text: the four keys of the original, and with a PoseFit the camera's
    pose (camera_pose: tycho_common.camera_model.CameraModel.to_values, and the fit's figures).
    `origin`: what the calibration came from and what wrote it (default: the board's calibrator)."""
    if origin is None:
        origin = ('%d frames of the board, fit residual %.2f mm.\n# Written by tycho_transformer calibrator '
                  '(roslaunch tycho_launchers transformer_calibration.launch).' % (frames, residual_m * 1e3))
    header = '# Tycho transformer calibration, %s: %s\n' % (time.strftime('%Y-%m-%d %H:%M:%S'), origin)
    doc = dict(calibration._asdict())
    if pose is not None:
        header += ('# camera_pose: the camera\'s optical frame in the arena frame (the transformer projects through it);\n'
                   '# the four keys above are the original\'s similarity, kept for the original\'s tools.\n')
        doc['camera_pose'] = dict(pose.model.to_values(), fit={
            'reference_px': round(pose.reference_px, 4), 'placements_px': round(pose.placements_px, 4),
            'reference_mm': round(pose.reference_mm, 4), 'view_error_mm': round(pose.view_error_mm, 4),
            'placements': pose.placements})
    # PyYAML writes floats so that YAML 1.1 (rosparam) reads them back as floats, e.g. 1.0e-05.
    return header + yaml.safe_dump(doc, default_flow_style=None, sort_keys=False)
