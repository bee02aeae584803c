"""What the fusion takes from the cameras: each transformer's frames (tycho_msgs/TagPoses, one per
image, every tag it saw) and view outline (geometry_msgs/PolygonStamped), checked, as arrays for the
engine. The engine itself refuses unserved tags, poses that are not finite, covariances that are not
positive semi-definite, wrong frames and stamps older than a topic's previous one."""
import collections
import statistics

import numpy as np

from tycho_common.checks import Problem, listed
from tycho_common.geometry import convex_polygon, inside_convex

VIEW_MARGIN = 0.10   # m a pose may lie outside its camera's view: half a marker, and calibration error
#: Poses one camera frame may hold: one per ID of the largest ArUco dictionary (4x4_1000). A larger
#: message is refused unread, so that one message's cost stays bounded.
MAX_FRAME_POSES = 1000

Measurements = collections.namedtuple('Measurements', 'sensors tag_ids stamps frame_ids x y yaw covariances')
Measurements.__doc__ = """Poses for FusionEngine.add_batch, k of each (covariances (k, 3, 3))."""


class CameraViews(object):
    """The latest valid view outline of each sensor (camera)."""

    def __init__(self, sensor_count, world_frame, margin=VIEW_MARGIN):
        self.polygons = [None] * sensor_count
        self.world_frame, self.margin = world_frame, margin

    def update(self, sensor, msg, what):
        """Takes a PolygonStamped as sensor's view; a Problem if it is not a usable outline."""
        polygon = np.array([[p.x, p.y] for p in msg.polygon.points], np.float64).reshape(-1, 2)
        if msg.header.frame_id != self.world_frame:
            return Problem('view frame', '%s: view in frame %r, not %r; ignored' % (what, msg.header.frame_id,
                                                                                   self.world_frame))
        if not convex_polygon(polygon):
            return Problem('view shape', '%s: view is not a finite convex polygon of 3 or more vertices; ignored'
                           % what)
        self.polygons[sensor] = polygon
        return None

    def inside(self, sensor, xy):
        """(k,) bool: which points lie in the sensor's view (with the margin); in any known view when
        the sensor's own is not known yet; all of them while no view is known at all."""
        own = self.polygons[sensor]
        known = [own] if own is not None else [p for p in self.polygons if p is not None]
        if not known:
            return np.ones(len(xy), bool)
        return np.any([inside_convex(xy, polygon, self.margin) for polygon in known], axis=0)


def frame_measurements(sensor, msg, now, stamp_check, views, what):
    """(Measurements or None, [Problem]) of one TagPoses message from `sensor` received at `now`: the
    whole frame is refused for a bad stamp or more than MAX_FRAME_POSES poses; an ID that appears
    more than once in the frame (which of them is the tag?) and poses outside the camera's view are
    dropped. At most one Problem per kind and message."""
    stamp = msg.header.stamp
    problem = stamp_check.problem(stamp.secs, stamp.nsecs, now, what)
    if problem:
        return None, [problem]
    k = len(msg.tags)
    if k > MAX_FRAME_POSES:
        return None, [Problem('too many poses', '%s: a frame of %d poses (at most %d: one per tag ID); refused'
                              % (what, k, MAX_FRAME_POSES))]
    tag_ids = np.fromiter((t.id for t in msg.tags), np.int64, k)
    values = np.array([(t.x, t.y, t.yaw) for t in msg.tags], np.float64).reshape(k, 3)
    covariances = np.array([t.covariance for t in msg.tags], np.float64).reshape(k, 3, 3)
    problems = []
    unique, counts = np.unique(tag_ids, return_counts=True)
    keep = ~np.isin(tag_ids, unique[counts > 1])
    if not keep.all():
        problems.append(Problem('repeated tag', '%s: tag %s more than once in one frame; all of its poses ignored'
                                % (what, listed(tag_ids[~keep].tolist()))))
    outside = keep & ~views.inside(sensor, values[:, :2])
    if outside.any():
        j = np.flatnonzero(outside)[0]
        problems.append(Problem('outside the view', '%s: tag %s outside the camera\'s view (tag %d at (%.3f, %.3f) m); '
                                'ignored' % (what, listed(tag_ids[outside].tolist()), tag_ids[j], values[j, 0], values[j, 1])))
    keep &= ~outside
    values, tag_ids, covariances = values[keep], tag_ids[keep], covariances[keep]
    k = len(tag_ids)
    return Measurements(np.full(k, sensor, np.int64), tag_ids, np.full(k, stamp.to_sec()),
                        [msg.header.frame_id] * k, values[:, 0], values[:, 1], values[:, 2], covariances), problems


def joined(measurements):
    """One Measurements of several."""
    return Measurements(*[np.concatenate(parts) if not isinstance(parts[0], list) else sum(parts, [])
                          for parts in zip(*measurements)])


class WaitingFrames(object):
    """The camera frames received and not yet fused, and which of them may be fused on arrival,
    before the next tick: those that no live camera can still deliver an earlier or simultaneous
    frame of. Each camera's frames come in stamp order, so after a frame stamped s its next one is
    stamped about s + its period; a frame stamped t is complete once every camera that delivered a
    frame in the last `live_for` seconds has its next frame due later than t (by a quarter period at
    least: frames of one trigger, or nearly, are fused together). Synchronised cameras then fuse a
    stamp as soon as its last frame is in. A tick takes what is complete by then and what has waited
    `max_wait` s (a lost frame, a camera gone quiet), not a frame whose other cameras' frames of
    its time are still on their way: fused without them, a tag's pose at that time would be published
    without the cameras that come later, and their frames of the same time could not change it."""

    STEPS = 8          # stamp steps each camera's period is the median of
    SAME_TIME = 0.25   # of a period: a later frame this close counts as simultaneous

    def __init__(self, sensor_count, live_for=0.5, capacity=200, max_wait=0.1):
        self.live_for, self.capacity, self.sensor_count = live_for, capacity, sensor_count
        self.max_wait = max_wait
        self.reset()

    def reset(self):
        self.waiting = collections.deque(maxlen=self.capacity)    # (stamp s, arrival s, frame)
        self.latest = np.full(self.sensor_count, -np.inf)          # newest stamp of each camera
        self.arrival = np.full(self.sensor_count, -np.inf)         # when it came (the node's clock)
        self.steps = [collections.deque(maxlen=self.STEPS) for _ in range(self.sensor_count)]
        self.period = np.full(self.sensor_count, np.nan)            # the median of its steps

    def arrived(self, sensor, stamp, frame, now):
        """[frames complete now, oldest first] after `frame`, stamped `stamp` (s), came from `sensor` at `now`."""
        self.waiting.append((stamp, now, frame))
        if stamp > self.latest[sensor]:
            if np.isfinite(self.latest[sensor]):
                self.steps[sensor].append(stamp - self.latest[sensor])
                self.period[sensor] = statistics.median(self.steps[sensor])
            self.latest[sensor] = stamp
        self.arrival[sensor] = now
        return self._take(self.horizon(now), -np.inf)

    def take_due(self, now):
        """[frames complete at `now` or waiting since max_wait s, oldest arrival first] (the tick's)."""
        return self._take(self.horizon(now), now - self.max_wait)

    def _take(self, horizon, arrived_by):
        due = [(t < horizon or a <= arrived_by) for t, a, _ in self.waiting]
        if not any(due):
            return []
        taken = [f for (_, _, f), d in zip(self.waiting, due) if d]
        later = [w for w, d in zip(self.waiting, due) if not d]
        self.waiting.clear()
        self.waiting.extend(later)
        return taken

    def horizon(self, now):
        """Frames stamped before this time (s) are complete; -inf while a live camera's period is unknown."""
        live = now - self.arrival <= self.live_for
        if not live.any() or np.isnan(self.period[live]).any():
            return -np.inf
        return float(np.min(self.latest[live] + (1.0 - self.SAME_TIME) * self.period[live]))


def fuse_tick(engine, frames, now, stamp_check, views, names):
    """(the tick's Estimates, [Problem]) of one tick of the fusion at `now`: the frames [(sensor,
    TagPoses)] received since the last tick are checked (frame_measurements; `names`: each sensor's
    topic, for the problems) and fused, then the engine ticks."""
    measurements, problems = [], []
    for sensor, msg in frames:
        frame, frame_problems = frame_measurements(sensor, msg, now, stamp_check, views, 'fusion: ' + names[sensor])
        problems += frame_problems
        if frame is not None:
            measurements.append(frame)
    if measurements:
        problems += [Problem(p.kind, 'fusion: ' + p.text) for p in engine.add_batch(*joined(measurements))]
    return engine.tick(now), problems


class InconsistentCameras(object):
    """The cameras that the consistency monitor (tycho_monitor's consistency node) has in ERROR on
    /diagnostics: poses off the other cameras' by centimetres. Their frames are left out until they
    agree again."""

    def __init__(self, cameras):
        self.cameras = set(cameras)
        self.out = {}      # camera → the monitor's message

    def update(self, array):
        """[(camera, left out now, the monitor's message)] of the cameras whose state this
        DiagnosticArray changes."""
        changes = []
        for status in array.status:
            node = status.name.split(':', 1)[0].strip('/').split('/')[-1]
            if node != 'consistency' or status.hardware_id not in self.cameras:
                continue
            level = ord(status.level) if isinstance(status.level, bytes) else int(status.level)
            camera, error = status.hardware_id, level == 2
            if error and camera not in self.out:
                changes.append((camera, True, status.message))
            elif not error and camera in self.out:
                changes.append((camera, False, status.message))
            if error:
                self.out[camera] = status.message
            else:
                self.out.pop(camera, None)
        return changes

    def left_out(self, camera):
        return camera in self.out
