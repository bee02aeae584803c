"""The region of interest of a camera: a polygon in full-resolution image pixels, its YAML file (the
original's schema, `point_<k>: [x, y]`) and its mask; what the tracker masks its images with and the
cropper (tycho_cropper) writes and applies.

A crop file is refused, with one line naming the file and the command that makes it, when it is
missing, larger than MAX_FILE_BYTES or nested deeper than MAX_DEPTH (both checked before it is
parsed: a parser's time and memory grow with them), not YAML, not a mapping, has more than
MAX_VERTICES vertices, a vertex that is not two numbers within ±MAX_COORDINATE, a gap in its
numbering, fewer than three vertices or no area. Vertices outside the image are clamped to it (with a
warning)."""
import os

import numpy as np

from tycho_common.checks import Problem

CALIBRATION_COMMAND = 'roslaunch tycho_launchers cropper_calibration.launch'
KEY_PREFIX = 'point_'
# Bounds far above any region of interest (the calibration writes a few dozen vertices, 25 bytes each).
MAX_FILE_BYTES = 64 * 1024
MAX_DEPTH = 8                 # nested [ ] / { }; a crop file has one level
MAX_VERTICES = 1000
MAX_COORDINATE = 1e6          # px


class CropFileError(ValueError):
    """A crop file that cannot be used; the text names the file and the fix, `kind` (a fixed name, for
    rate-limited logs: each kind of mistake is said at once) what is wrong."""

    def __init__(self, text, kind):
        ValueError.__init__(self, text)
        self.kind = kind


def polygon_problem(vertices):
    """Why `vertices` [(x, y)] cannot be a region of interest, or None."""
    if len(vertices) < 3:
        return 'a polygon needs at least 3 vertices (it has %d)' % len(vertices)
    if polygon_area(vertices) < 1.0:
        return 'the polygon has no area (its vertices are on one line)'
    return None


def polygon_area(vertices):
    """Area (px²) of the polygon, whichever way its vertices turn."""
    xs, ys = np.array([v[0] for v in vertices], float), np.array([v[1] for v in vertices], float)
    return 0.5 * abs(float(np.dot(xs, np.roll(ys, -1)) - np.dot(ys, np.roll(xs, -1))))


def _coordinate(v):
    # Compared before any conversion: an integer of 400 digits is not a float.
    return isinstance(v, (int, float)) and not isinstance(v, bool) and -MAX_COORDINATE <= v <= MAX_COORDINATE


def _vertex(key, value):
    if not isinstance(value, (list, tuple)) or len(value) < 2 or not all(_coordinate(v) for v in value[:2]):
        shown = repr(value)
        raise ValueError('%s must be [x, y], two numbers (pixels, within ±%g), not %s'
                         % (key, MAX_COORDINATE, shown if len(shown) <= 60 else shown[:60] + '…'))
    return int(round(value[0])), int(round(value[1]))


def nesting_depth(text):
    """The deepest nesting of YAML flow collections ([ ] and { }) in `text`, quoted text aside."""
    depth = deepest = 0
    quote = None
    for char in text:
        if quote:
            if char == quote:
                quote = None
        elif char in '"\'':
            quote = char
        elif char in '[{':
            depth += 1
            deepest = max(deepest, depth)
        elif char in ']}':
            depth -= 1
    return deepest


def vertices_from_mapping(mapping):
    """[(x, y)] of the `point_0`, `point_1`, … entries (other keys are ignored); ValueError saying why
    they are not a polygon."""
    if not isinstance(mapping, dict):
        raise ValueError('expected a mapping point_0: [x, y], point_1: …, not %s' % type(mapping).__name__)
    numbered = {}
    for key, value in mapping.items():
        suffix = str(key)[len(KEY_PREFIX):]
        if str(key).startswith(KEY_PREFIX) and suffix.isdigit():
            numbered[int(suffix)] = _vertex(key, value)
    missing = [k for k in range(len(numbered)) if k not in numbered]
    if missing:
        raise ValueError('point_%d is missing (the vertices are point_0, point_1, … without gaps)' % missing[0])
    vertices = [numbered[k] for k in range(len(numbered))]
    problem = polygon_problem(vertices)
    if problem:
        raise ValueError(problem)
    return vertices


def load_polygon(path):
    """The vertices of the crop file at `path`; CropFileError naming the file and the fix."""
    import yaml
    fix = 'make it with `%s`, or run without crop:=true' % CALIBRATION_COMMAND
    try:
        with open(path, 'rb') as stream:
            data = stream.read(MAX_FILE_BYTES + 1)
    except (IOError, OSError) as error:
        raise CropFileError('crop file %s cannot be read (%s): %s' % (path, error.strerror or error, fix),
                            'crop file unreadable')
    if len(data) > MAX_FILE_BYTES:
        raise CropFileError('crop file %s is larger than %d kB, far more than a region of interest needs: %s'
                            % (path, MAX_FILE_BYTES // 1024, fix), 'crop file too large')
    text = data.decode('utf-8', 'replace')
    if nesting_depth(text) > MAX_DEPTH:
        raise CropFileError('crop file %s nests lists deeper than %d levels, not a region of interest: %s'
                            % (path, MAX_DEPTH, fix), 'crop file too deep')
    try:
        mapping = yaml.safe_load(text)
    except (yaml.YAMLError, RecursionError, ValueError) as error:
        raise CropFileError('crop file %s is not YAML (%s): %s' % (path, str(error).replace('\n', ' ')[:200], fix),
                            'crop file not YAML')
    count = sum(str(key).startswith(KEY_PREFIX) for key in mapping) if isinstance(mapping, dict) else 0
    if count > MAX_VERTICES:
        raise CropFileError('crop file %s: %d vertices (at most %d): %s' % (path, count, MAX_VERTICES, fix),
                            'crop file too many vertices')
    try:
        return vertices_from_mapping(mapping)
    except ValueError as error:
        raise CropFileError('crop file %s: %s: %s' % (path, error, fix), 'crop file polygon')


def polygon_yaml(vertices):
    """The crop file's text: the original's schema, one `point_<k> : [x, y]` line per vertex."""
    return ''.join('%s%d : [%d, %d]\n' % (KEY_PREFIX, k, x, y) for k, (x, y) in enumerate(vertices))


def clamp_polygon(vertices, width, height):
    """(vertices inside the width × height image, whether any had to move)."""
    clamped = [(min(max(x, 0), width - 1), min(max(y, 0), height - 1)) for x, y in vertices]
    return clamped, clamped != list(vertices)


def polygon_mask(vertices, width, height):
    """uint8 height × width: 255 inside the polygon (edges included, 8-connected, no anti-aliasing, as
    the original), 0 outside."""
    import cv2
    mask = np.zeros((height, width), np.uint8)
    cv2.fillPoly(mask, [np.array(vertices, np.int32).reshape(-1, 1, 2)], 255, cv2.LINE_8)
    return mask


class CropSource(object):
    """A camera's crop file, read when it first matters and again whenever it changes on disk (checked
    at most every `recheck` s), and its mask, built once per polygon and image size.

    The mask has the image's own shape, so that applying it is one pass over the pixels."""

    def __init__(self, path, recheck=1.0):
        self.path, self.recheck = path, recheck
        self._checked, self._stamp = -float('inf'), None
        self._vertices, self._problem = None, None
        self._cache = None     # (vertices, image shape, mask, warning)
        self._warned = None

    def _file_stamp(self):
        try:
            info = os.stat(self.path)
        except OSError:
            return None
        return info.st_mtime_ns, info.st_size, info.st_ino

    def _refresh(self, now):
        if now - self._checked < self.recheck:
            return
        self._checked = now
        stamp = self._file_stamp()
        if stamp == self._stamp and (stamp is not None or self._problem):
            return
        self._stamp = stamp
        try:
            self._vertices, self._problem = load_polygon(self.path), None
        except CropFileError as error:
            self._vertices, self._problem = None, Problem(error.kind, str(error))

    def file_problem(self, now):
        """The Problem (kind, text) of a file that cannot be used (the image aside), or None."""
        self._refresh(now)
        return self._problem

    def mask(self, shape, now):
        """(mask of an image of `shape` (h, w) or (h, w, channels) — same shape, 255 inside — or None,
        Problem or None, warning text or None)."""
        self._refresh(now)
        if self._vertices is None:
            return None, self._problem, None
        height, width = shape[:2]
        cache = self._cache
        if cache is None or cache[:2] != (self._vertices, tuple(shape)):
            clamped, moved = clamp_polygon(self._vertices, width, height)
            warning = None
            if moved:
                warning = ('crop file %s: vertices outside the %d × %d image were moved to its edge; check the '
                           'region with `%s`' % (self.path, width, height, CALIBRATION_COMMAND))
            problem = polygon_problem(clamped)
            if problem:
                self._cache = None
                return None, Problem('crop file polygon', 'crop file %s, inside the %d × %d image: %s; make it again '
                                     'with `%s`' % (self.path, width, height, problem, CALIBRATION_COMMAND)), None
            mask = polygon_mask(clamped, width, height)
            if len(shape) == 3:
                mask = np.repeat(mask[:, :, None], shape[2], axis=2)
            cache = self._cache = (self._vertices, tuple(shape), mask, warning)
        return cache[2], None, cache[3]

    def checked_mask(self, shape, now, warn):
        """(mask of an image of `shape`, None), or (None, Problem) when the file cannot be used;
        warn(text) once for each new warning (vertices moved into the image)."""
        mask, problem, warning = self.mask(shape, now)
        if problem:
            return None, problem
        if warning and warning != self._warned:
            warn(warning)
        self._warned = warning
        return mask, None

    def crop(self, image, now, warn):
        """(`image` with everything outside the polygon black, None), or (None, Problem) when the
        file cannot be used (a Problem); warn as checked_mask."""
        mask, problem = self.checked_mask(image.shape, now, warn)
        return (None, problem) if problem else (apply_mask(image, mask), None)


def apply_mask(image, mask):
    """`image` with the pixels outside `mask` (same shape, 0 or 255) black: one pass, a new array."""
    import cv2
    return cv2.bitwise_and(image, mask)
