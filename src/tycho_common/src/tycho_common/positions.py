"""The trackers' two outputs, their only encoders and decoders: what the transformers and the
calibrators read (tycho_tracker publishes, tycho_transformer consumes; neither imports the other).

`tracker/positions_stamped` (std_msgs/UInt32MultiArray), the original's layout, empty `layout`:

    data = [stamp sec, stamp nsec, id_0, x0, y0, x1, y1, x2, y2, x3, y3, id_1, ...]

nine entries per detected marker, corners in OpenCV's order (TL, TR, BR, BL), in whole pixels. The
original truncated the sub-pixel corners toward zero; here they are rounded to the nearest unit and
clamped at 0 (truncation biased every position by half a pixel, and a negative corner was undefined).

`tracker/marker_corners` (tycho_msgs/MarkerCorners): the same markers with their corners as floats,
and the image's header and size. Whole pixels lose up to half a pixel per corner, about 1.5° of yaw
on a 16 px marker.
"""
import collections

import genpy
import numpy as np
from std_msgs.msg import UInt32MultiArray
from tycho_msgs.msg import MarkerCorners

from tycho_common.checks import MAX_IMAGE_SIDE, Problem

POSITIONS_TOPIC = 'tracker/positions_stamped'
CORNERS_TOPIC = 'tracker/marker_corners'
HEADER_LENGTH = 2
STRIDE = 9
_UINT32_MAX = 2 ** 32 - 1

PositionsFrame = collections.namedtuple('PositionsFrame', 'secs nsecs ids corners')
PositionsFrame.__doc__ = """A decoded message: stamp (secs, nsecs), ids (n,) int, corners (n, 4, 2) float
in pixels."""


class MalformedPositions(ValueError):
    """A positions message that does not follow its layout; `kind` names the problem for rate limiting."""

    def __init__(self, kind, text):
        ValueError.__init__(self, text)
        self.kind = kind


def topic_of(subpixel):
    """The tracker topic a consumer reads, and its message class: sub-pixel corners or the original's
    whole pixels."""
    return (CORNERS_TOPIC, MarkerCorners) if subpixel else (POSITIONS_TOPIC, UInt32MultiArray)


def encode_positions(secs, nsecs, ids, corners):
    """The `data` list of positions_stamped for a frame stamped (secs, nsecs) with markers `ids` and
    `corners` (n, 4, 2) in pixels."""
    ids = np.asarray(ids, np.int64).reshape(-1)
    corners = np.asarray(corners, np.float64).reshape(len(ids), 8)
    body = np.empty((len(ids), STRIDE), np.int64)
    body[:, 0] = ids
    body[:, 1:] = np.clip(np.rint(corners), 0, _UINT32_MAX)
    return [int(secs), int(nsecs)] + body.reshape(-1).tolist()


def decode_positions(data):
    """PositionsFrame of a positions_stamped `data` array; MalformedPositions if its length is not 2 + 9k."""
    n_values = len(data)
    if n_values < HEADER_LENGTH or (n_values - HEADER_LENGTH) % STRIDE:
        raise MalformedPositions('positions length', 'positions_stamped has %d entries; expected 2 + 9k (stamp, then '
                                 'id and four x, y corners per marker)' % n_values)
    body = np.asarray(data[HEADER_LENGTH:], np.int64).reshape(-1, STRIDE)
    return PositionsFrame(int(data[0]), int(data[1]), body[:, 0].copy(), body[:, 1:].reshape(-1, 4, 2).astype(np.float64))


def positions_message(secs, nsecs, ids, corners):
    """The positions_stamped UInt32MultiArray of a frame: whole pixels, empty layout (the original's)."""
    return UInt32MultiArray(data=encode_positions(secs, nsecs, ids, corners))


def corners_message(secs, nsecs, frame_id, width, height, ids, corners):
    """The tycho_msgs/MarkerCorners of a frame from an image stamped (secs, nsecs) of `frame_id`,
    `width` × `height` px."""
    message = MarkerCorners(width=width, height=height)
    message.header.stamp, message.header.frame_id = genpy.Time(secs, nsecs), frame_id
    message.ids = np.asarray(ids, np.int64).reshape(-1).tolist()
    message.corners = np.asarray(corners, np.float64).reshape(-1).tolist()
    return message


def frame_of_message(message):
    """(PositionsFrame, the image's (width, height) or None when the message does not say) of either
    tracker output (also a bag's: rosbag reads into classes of its own, of the same _type);
    MalformedPositions for one that does not follow its layout."""
    if message._type == MarkerCorners._type:
        if len(message.corners) != 8 * len(message.ids):
            raise MalformedPositions('corners length', 'marker_corners has %d corner values for %d markers; expected '
                                     '8 per marker' % (len(message.corners), len(message.ids)))
        if not (0 < message.width <= MAX_IMAGE_SIDE and 0 < message.height <= MAX_IMAGE_SIDE):
            raise MalformedPositions('corners image size', 'marker_corners of a %d x %d image (width and height must '
                                     'be 1 … %d)' % (message.width, message.height, MAX_IMAGE_SIDE))
        stamp = message.header.stamp
        return (PositionsFrame(stamp.secs, stamp.nsecs, np.asarray(message.ids, np.int64),
                               np.asarray(message.corners, np.float64).reshape(-1, 4, 2)),
                (message.width, message.height))
    if message.layout.dim or message.layout.data_offset:
        raise MalformedPositions('positions layout', 'positions_stamped with a layout (%s): it carries whole pixels '
                                 'with an empty layout; sub-pixel corners come on %s'
                                 % ([d.label for d in message.layout.dim], CORNERS_TOPIC))
    return decode_positions(message.data), None


MIN_MARKER_AREA = 9.0    # px²: a 3 × 3 px square; the arena's markers are 16–20 px wide
# A marker's edges are found against the tag's white margin (1/8 of the marker's side) around it: a
# marker cut by the image's edge is still detected, its corners on the edge rather than where they
# are (2 px, 4 mm, off on the simulated arena). For poses, its corners must lie this fraction of its
# side inside the image (and MIN_EDGE_MARGIN px at least).
EDGE_MARGIN = 0.2
MIN_EDGE_MARGIN = 2.0    # px


def usable_markers(frame, width, height, edge_margin=EDGE_MARGIN):
    """(the frame with its usable markers only, [Problem] for the others) of a decoded frame from an
    image `width` × `height` px: a marker is usable when its corners lie inside the image by
    `edge_margin` of its side (MIN_EDGE_MARGIN px at least; 0: anywhere inside) and form a convex
    quadrilateral of at least MIN_MARKER_AREA px², turning the way OpenCV orders corners (TL, TR, BR,
    BL: clockwise on the image)."""
    finite = np.isfinite(frame.corners).all(axis=(1, 2))
    corners = np.where(finite[:, None, None], frame.corners, 0.0)     # those are dropped: no NaN arithmetic
    x, y = corners[..., 0], corners[..., 1]
    edges = np.roll(corners, -1, axis=1) - corners
    margin = np.maximum(MIN_EDGE_MARGIN, edge_margin * np.hypot(edges[..., 0], edges[..., 1]).mean(axis=1)) \
        if edge_margin > 0 else np.zeros(len(corners))
    inside = finite & ((x >= margin[:, None]) & (x <= width - margin[:, None]) &
                       (y >= margin[:, None]) & (y <= height - margin[:, None])).all(axis=1)
    turns = edges[..., 0] * np.roll(edges, -1, axis=1)[..., 1] - edges[..., 1] * np.roll(edges, -1, axis=1)[..., 0]
    area = 0.5 * np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y, axis=1)
    square = (turns > 0).all(axis=1) & (area >= MIN_MARKER_AREA)
    problems = []
    for k in np.flatnonzero(~finite):
        problems.append(Problem('corners not finite', 'tag %d: a corner is not a finite number; marker dropped'
                                % frame.ids[k]))
    for k in np.flatnonzero(finite & ~inside):
        near = ' or within %.1f px of its edge (the marker may be cut off)' % margin[k] if margin[k] else ''
        problems.append(Problem('corners at the image edge', 'tag %d: a corner outside the %d x %d image%s; marker '
                                'dropped' % (frame.ids[k], width, height, near)))
    for k in np.flatnonzero(inside & ~square):
        problems.append(Problem('degenerate marker', 'tag %d: corners are not a convex marker of at least %g px² '
                                'in OpenCV\'s order (area %.1f px²); marker dropped' % (frame.ids[k], MIN_MARKER_AREA,
                                                                                     area[k])))
    keep = inside & square
    return frame._replace(ids=frame.ids[keep], corners=frame.corners[keep]), problems
