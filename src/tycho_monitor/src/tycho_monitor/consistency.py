"""Whether the cameras agree: every tag that two cameras see at the same time is a check of one
camera's calibration against the other's.

For each pair of overlapping cameras, the differences between their poses of the same tags over a
sliding window are fitted robustly by a small planar similarity (offset, rotation, scale about the
overlap's centre). From the pairs, each camera's own error is solved for: an offset at the centre of
its view, a rotation and a scale about it. Only differences between cameras are observable, so the
solution is fixed by taking the median camera as right: with three or more cameras, one bumped camera
carries the whole disagreement and the others none; with two, it is shared between them.

Cameras need not be synchronised: a pose of one camera is compared with the other camera's pose of
the same tag interpolated between the two frames around it.
"""
import collections
import math
import threading

import numpy as np

from tycho_common.health import ERROR, OK, WARN
from tycho_common.interpolation import tags_at

HUBER = 2.5              # residuals beyond this many robust standard deviations weigh less
ITERATIONS = 6
MAX_MATCHES = 20000      # per pair and window (3 s of 20 tags at 15 fps is under 1 000)
MIN_SPREAD = 0.05        # m: rotation and scale need tags this far apart (their spread's standard deviation)
MAX_COORDINATE = 100.0   # m: a pose farther from the arena's origin is no arena's

Frame = collections.namedtuple('Frame', 'stamp tags')     # tags: {id: (x, y)}
# A pair's fit: how camera `first`'s poses differ from camera `second`'s over the window: the offset
# (m) at `centre`, the rotation (rad) and the scale (fraction) about it; `count` matches, `scatter`
# (m) the robust standard deviation of what the fit leaves; rotation and scale None where the tags were
# too close together to tell them.
PairFit = collections.namedtuple('PairFit', 'first second count centre offset rotation scale scatter')
# A camera's own error: its poses are off by offset (m, at `centre`, the centre of its view), rotated by
# `rotation` (rad) and scaled by `scale` about it; `worst` (m): the largest displacement where it was
# compared.
CameraError = collections.namedtuple('CameraError', 'camera centre offset rotation scale worst pairs')


def _perpendicular(points):
    """J·p: each (x, y) turned by +90°."""
    return np.stack([-points[..., 1], points[..., 0]], axis=-1)


class PairMatcher(object):
    """Pairs up the tag poses of several cameras taken at the same time. add(camera, frame) returns
    the new matches [(first, second, points (n, 2), differences (n, 2))], `first` < `second`, a
    difference being first's pose less second's (interpolated to first's stamp, or the reverse)."""

    def __init__(self, cameras, keep=4):
        self.frames = {camera: collections.deque(maxlen=keep) for camera in cameras}

    def reset(self):
        for frames in self.frames.values():
            frames.clear()

    def add(self, camera, frame):
        own = self.frames[camera]
        previous = own[-1].stamp if own else -math.inf
        if frame.stamp <= previous:
            return []
        own.append(frame)
        matches = []
        for other, frames in self.frames.items():
            if other == camera or not frames:
                continue
            # This frame against the other camera's frames around it, when those are already here...
            found = _compare(frame, frames)
            if found is not None:
                matches.append(_ordered(camera, other, *found))
            # ...and the other camera's frames since this camera's previous one, which waited for it.
            for waiting in frames:
                if previous < waiting.stamp < frame.stamp:
                    found = _compare(waiting, [own[-2], frame] if len(own) > 1 else [frame])
                    if found is not None:
                        matches.append(_ordered(other, camera, *found))
        return [m for m in matches if len(m[2])]


def _compare(frame, others):
    """(points, frame's poses less the others' interpolated at its stamp) of the tags in both, or None
    when `others` hold no frames around frame's stamp (or only ones too far apart)."""
    theirs = tags_at(frame.stamp, others)
    if theirs is None:
        return None
    ids = [j for j in frame.tags if j in theirs]
    if not ids:
        return np.zeros((0, 2)), np.zeros((0, 2))
    mine = np.array([frame.tags[j] for j in ids], float)
    theirs = np.array([theirs[j] for j in ids], float)
    return (mine + theirs) / 2, mine - theirs


def _ordered(camera, other, points, differences):
    return (camera, other, points, differences) if camera < other else (other, camera, points, -differences)


class PairWindow(object):
    """The matches of one pair of cameras over the last `window` s; arrays() are joined once for all
    the readers of a window until it changes. Safe to add from one thread while another reads (the
    node's subscribers and its timer)."""

    def __init__(self, window):
        self.window = window
        self.entries = collections.deque()     # (stamp, points, differences)
        self.count = 0
        self.joined = None
        self.lock = threading.Lock()

    def add(self, stamp, points, differences):
        with self.lock:
            self.entries.append((stamp, points, differences))
            self.count += len(points)
            self.joined = None
            self._trim(stamp)

    def trim(self, now):
        with self.lock:
            self._trim(now)

    def _trim(self, now):
        while self.entries and (self.entries[0][0] < now - self.window or self.count > MAX_MATCHES):
            self.count -= len(self.entries.popleft()[1])
            self.joined = None

    def arrays(self):
        """(points (n, 2), differences (n, 2)) of the window."""
        with self.lock:
            if self.joined is None:
                self.joined = ((np.concatenate([e[1] for e in self.entries]), np.concatenate([e[2] for e in self.entries]))
                               if self.entries else (np.zeros((0, 2)), np.zeros((0, 2))))
            return self.joined


def fit_pair(first, second, points, differences):
    """PairFit of differences (n, 2) at points (n, 2): differences ≈ offset + rotation·J(p − c) +
    scale·(p − c), c the points' median, fitted by least squares reweighted against outliers (a
    misread tag, a pose from a frame that moved). Rotation and scale are None where the tags are too
    close together to tell them (MIN_SPREAD)."""
    centre = np.median(points, axis=0)
    local = points - centre
    spread = math.sqrt(float(np.mean(np.sum(local ** 2, axis=1))) / 2)
    turn = spread >= MIN_SPREAD
    rows = []
    for axis in range(2):
        columns = [np.eye(2)[axis][None, :].repeat(len(points), axis=0)]
        if turn:
            columns += [_perpendicular(local)[:, axis:axis + 1], local[:, axis:axis + 1]]
        rows.append(np.concatenate(columns, axis=1))
    design = np.concatenate(rows)                                # 2n × (2 or 4)
    target = np.concatenate([differences[:, 0], differences[:, 1]])
    weights = np.ones(len(target))
    for _ in range(ITERATIONS):
        root = np.sqrt(weights)
        solution = np.linalg.lstsq(design * root[:, None], target * root, rcond=None)[0]
        residual = target - design @ solution
        sigma = max(1.4826 * float(np.median(np.abs(residual))), 1e-6)
        weights = np.minimum(1.0, HUBER * sigma / np.maximum(np.abs(residual), 1e-12))
    rotation, stretch = (float(solution[2]), float(solution[3])) if turn else (None, None)
    return PairFit(first, second, len(points), centre, solution[:2].copy(), rotation, stretch, sigma)


def solve_cameras(fits, centres):
    """{camera: CameraError or None} from the PairFits of overlapping pairs and each camera's view
    centre (x, y); None for a camera that overlaps no other (nothing to compare it with).
    `centres`: {camera: (x, y)}; each CameraError's `worst` is left 0 (see worst_displacement)."""
    cameras = sorted(centres)
    result = {camera: None for camera in cameras}
    for group in _connected(cameras, fits):
        if len(group) < 2:
            continue
        result.update(_solve_group(group, [f for f in fits if f.first in group], centres))
    return result


def _connected(cameras, fits):
    groups = {camera: {camera} for camera in cameras}
    for f in fits:
        merged = groups[f.first] | groups[f.second]
        for camera in merged:
            groups[camera] = merged
    unique = []
    for group in groups.values():
        if group not in unique:
            unique.append(group)
    return [sorted(g) for g in unique]


def _solve_group(group, fits, centres):
    """Each camera's (offset x, y, rotation, scale) at its view centre n: its poses off by
    e(p) = offset + rotation·J(p − n) + scale·(p − n). A pair's fit at its centre m observes
    e_first(m) − e_second(m) and the differences of rotation and scale; weighted by matches."""
    index = {camera: k for k, camera in enumerate(group)}
    rows, values, weights = [], [], []
    for f in fits:
        w = math.sqrt(f.count)
        for axis in range(2):
            row = np.zeros(4 * len(group))
            for camera, sign in ((f.first, 1.0), (f.second, -1.0)):
                k = 4 * index[camera]
                local = np.asarray(f.centre) - np.asarray(centres[camera])
                row[k + axis] = sign
                row[k + 2] = sign * _perpendicular(local)[axis]
                row[k + 3] = sign * local[axis]
            rows.append(row)
            values.append(f.offset[axis])
            weights.append(w)
        # Rotation and scale weigh as their displacement at a metre from the centre.
        for slot, value in ((2, f.rotation), (3, f.scale)):
            if value is None:
                continue
            row = np.zeros(4 * len(group))
            row[4 * index[f.first] + slot], row[4 * index[f.second] + slot] = 1.0, -1.0
            rows.append(row)
            values.append(value)
            weights.append(w)
    design, target, root = np.array(rows), np.array(values), np.sqrt(np.array(weights))
    solution = np.linalg.lstsq(design * root[:, None], target * root, rcond=None)[0].reshape(-1, 4)
    # The common part no comparison can see: take the median camera as right.
    turn, stretch = -np.median(solution[:, 2]), -np.median(solution[:, 3])
    n = np.array([centres[camera] for camera in group], float)
    shifted = solution[:, :2] + turn * _perpendicular(n) + stretch * n
    shifted -= np.median(shifted, axis=0)
    pairs = collections.Counter()
    for f in fits:
        pairs[f.first] += 1
        pairs[f.second] += 1
    return {camera: CameraError(camera, tuple(centres[camera]), shifted[k].copy(), float(solution[k, 2] + turn),
                                float(solution[k, 3] + stretch), 0.0, pairs[camera])
            for k, camera in enumerate(group)}


def worst_displacement(error, points):
    """The largest displacement (m) the CameraError gives a pose at `points` (k, 2)."""
    local = np.asarray(points, float).reshape(-1, 2) - np.asarray(error.centre)
    moved = error.offset + error.rotation * _perpendicular(local) + error.scale * local
    return float(max(np.hypot(moved[:, 0], moved[:, 1]).max(), math.hypot(*error.offset)))


def consistency_level(worst, params):
    """(level, message) of a camera whose poses are up to `worst` m off the other cameras'."""
    text = 'up to %.1f mm off the other cameras' % (worst * 1e3)
    if worst >= params['error_mm'] * 1e-3:
        return ERROR, text
    if worst >= params['warn_mm'] * 1e-3:
        return WARN, text
    return OK, text


class ConsistencyMonitor(object):
    """The check's state: recent frames of each camera, the matches of each pair over `window` s, the
    cameras' view outlines. A pair is fitted once it has `min_matches` matches in the window."""

    def __init__(self, cameras, window, min_matches):
        self.cameras = list(cameras)
        self.window, self.min_matches = window, min_matches
        self.views = {}
        self.reset()

    def reset(self):
        """Forgets every frame and match (the clock went back); the views stay (they are latched)."""
        self.matcher = PairMatcher(self.cameras)
        self.pairs = {}
        self.latest = -math.inf

    def set_view(self, camera, outline):
        self.views[camera] = np.asarray(outline, float)

    def add_frame(self, camera, stamp, tags):
        """tags: {id: (x, y)} of one image of `camera` (poses that are not finite or beyond
        MAX_COORDINATE are left out)."""
        finite = {j: xy for j, xy in tags.items() if all(math.isfinite(v) and abs(v) <= MAX_COORDINATE for v in xy)}
        self.latest = max(self.latest, stamp)
        for first, second, points, differences in self.matcher.add(camera, Frame(stamp, finite)):
            window = self.pairs.setdefault((first, second), PairWindow(self.window))
            window.add(stamp, points, differences)

    def fits(self):
        """PairFits of the pairs with enough recent matches."""
        fits = []
        for (first, second), window in sorted(self.pairs.items()):
            window.trim(self.latest)
            if window.count >= self.min_matches:
                fits.append(fit_pair(first, second, *window.arrays()))
        return fits

    def estimate(self):
        """(pair fits, {camera: CameraError or None}) of the cameras whose view is known; None for a
        camera no fitted pair compares. A CameraError's `worst` is its largest displacement where the
        camera sees tags that another camera sees too (its view's corners may lie off the arena)."""
        fits = self.fits()
        centres = {camera: tuple(self.views[camera].mean(axis=0)) for camera in self.cameras if camera in self.views}
        fits = [f for f in fits if f.first in centres and f.second in centres]
        errors = solve_cameras(fits, centres)
        result = {}
        for camera, error in errors.items():
            if error is not None:
                shared = [self.pairs[f.first, f.second].arrays()[0] for f in fits if camera in (f.first, f.second)]
                error = error._replace(worst=worst_displacement(error, np.concatenate(shared)))
            result[camera] = error
        return fits, result
