"""Detection rates of the tags, per bag and camera, and their ranking (no ROS, no plotting).

Two rates per camera k and tag j:
- `rate` (the original's definition): frames of camera k in which it published tag j's pose ÷ frames
  camera k's tracker processed. A tag the camera could not see counts as missed.
- `rate_in_view`: the same over only the frames in which camera k could see tag j: its pose (from any
  camera's detection within `window` s) lies inside camera k's calibrated view at least `margin` m
  from its edge, or camera k detected it. Frames where nobody knows where the tag was are left out.
"""
import collections
import csv
import io

import numpy as np

from tycho_common.geometry import inside_convex

TAG_HALF_DIAGONAL = 0.036   # m: a 5 cm tag (marker and margin) is wholly in view when its centre is this far in
MATCH_WINDOW = 0.1          # s: the cameras are not synchronised; a pose this close in time places the tag

CameraRecord = collections.namedtuple('CameraRecord', 'frames detections view')
CameraRecord.__doc__ = """One camera in one bag: frames (sorted unique int64 stamps, ns, of the tracker's
positions_stamped), detections ({tag: (stamps int64 (n,), xy (n, 2) m)} from its epuck_<j>/odom) and view
((m, 2) outline in the arena frame, or None when the bag has no view message)."""

CameraRates = collections.namedtuple('CameraRates', 'frames detected frames_in_view detected_in_view')
CameraRates.__doc__ = """Counts per tag (arrays over the tags): detected of frames; detected_in_view of
frames_in_view (None when the camera's view is unknown)."""


def camera_rates(cameras, camera, tags, margin=TAG_HALF_DIAGONAL, window=MATCH_WINDOW):
    """CameraRates of `camera` (a key of `cameras`, {name: CameraRecord}) for `tags`."""
    record = cameras[camera]
    frames = record.frames
    detected = np.zeros(len(tags), np.int64)
    visible = np.zeros(len(tags), np.int64) if record.view is not None else None
    detected_in_view = np.zeros(len(tags), np.int64) if record.view is not None else None
    for i, tag in enumerate(tags):
        own = record.detections.get(tag)
        seen = np.isin(frames, own[0]) if own is not None else np.zeros(len(frames), bool)
        detected[i] = seen.sum()
        if visible is None or not len(frames):
            continue
        stamps, xy = _all_detections(cameras, tag)
        in_view = seen.copy()
        if len(stamps):
            after = np.clip(np.searchsorted(stamps, frames), 0, len(stamps) - 1)
            before = np.clip(after - 1, 0, len(stamps) - 1)
            nearest = np.where(np.abs(stamps[before] - frames) <= np.abs(stamps[after] - frames), before, after)
            known = np.abs(stamps[nearest] - frames) <= window * 1e9
            inside = inside_convex(xy[nearest], record.view, -margin)
            in_view |= known & inside
        visible[i] = in_view.sum()
        detected_in_view[i] = (seen & in_view).sum()
    return CameraRates(len(frames), detected, visible, detected_in_view)


def _all_detections(cameras, tag):
    """(stamps sorted, xy) of every camera's detections of `tag`."""
    parts = [r.detections[tag] for r in cameras.values() if tag in r.detections]
    if not parts:
        return np.zeros(0, np.int64), np.zeros((0, 2))
    stamps = np.concatenate([p[0] for p in parts])
    xy = np.concatenate([p[1] for p in parts])
    order = np.argsort(stamps, kind='stable')
    return stamps[order], xy[order]


def ratio(numerator, denominator):
    """numerator / denominator elementwise, NaN where the denominator is 0."""
    numerator, denominator = np.asarray(numerator, float), np.asarray(denominator, float)
    with np.errstate(invalid='ignore', divide='ignore'):
        return np.where(denominator > 0, numerator / np.maximum(denominator, 1), np.nan)


def rate_of(rates):
    """(tags,) the original's rate, NaN for every tag when the camera processed no frame."""
    return ratio(rates.detected, np.full(len(rates.detected), rates.frames))


def rate_in_view_of(rates):
    """(tags,) the in-view rate, NaN where the tag was never in view (or the view is unknown)."""
    if rates.frames_in_view is None:
        return np.full(len(rates.detected), np.nan)
    return ratio(rates.detected_in_view, rates.frames_in_view)


def mean_over_cameras(per_camera):
    """(tags,) mean of the cameras' rates ([(tags,)]), ignoring NaN (a camera without frames or a tag
    never in a camera's view); NaN where no camera has a value."""
    stacked = np.vstack(per_camera) if per_camera else np.zeros((0, 0))
    counts = np.sum(np.isfinite(stacked), axis=0)
    sums = np.nansum(stacked, axis=0)
    return np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)


def ranking(matrix, tags):
    """Tags in order of descending median over the bags (rows of `matrix`, one column per tag); ties,
    and tags without any value (last), lower ID first."""
    medians = [np.nanmedian(column) if np.isfinite(column).any() else -np.inf for column in np.asarray(matrix).T]
    return [tag for _, tag in sorted(zip(medians, tags), key=lambda pair: (-pair[0], pair[1]))]


CSV_COLUMNS = ('bag', 'camera', 'tag', 'frames', 'detected', 'rate', 'frames_in_view', 'detected_in_view',
               'rate_in_view')


def _number(value):
    return '' if value is None or (isinstance(value, float) and not np.isfinite(value)) else (
        '%.6f' % value if isinstance(value, float) else str(value))


def rates_csv(results, tags):
    """The CSV text of `results` [(bag name, {camera: CameraRates})], in the order given: one row per bag,
    camera and tag, then the bag's 'mean' rows (mean over cameras); empty cells where a rate has no
    value. Same input, same bytes."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator='\n')
    writer.writerow(CSV_COLUMNS)
    for bag, per_camera in results:
        for camera, rates in per_camera.items():
            rate, in_view = rate_of(rates), rate_in_view_of(rates)
            for i, tag in enumerate(tags):
                writer.writerow([bag, camera, tag, rates.frames, int(rates.detected[i]), _number(float(rate[i])),
                                 '' if rates.frames_in_view is None else int(rates.frames_in_view[i]),
                                 '' if rates.frames_in_view is None else int(rates.detected_in_view[i]),
                                 _number(float(in_view[i]))])
        means = bag_means(per_camera)
        for i, tag in enumerate(tags):
            writer.writerow([bag, 'mean', tag, '', '', _number(float(means[0][i])), '', '', _number(float(means[1][i]))])
    return out.getvalue()


def bag_means(per_camera):
    """((tags,) mean rate, (tags,) mean in-view rate) over the cameras of one bag."""
    return (mean_over_cameras([rate_of(r) for r in per_camera.values()]),
            mean_over_cameras([rate_in_view_of(r) for r in per_camera.values()]))
