"""The `positions_stamped` wire format (std_msgs/UInt32MultiArray): the only encoder and decoder in
Tycho.

    data = [stamp sec, stamp nsec, id_0, x0, y0, x1, y1, x2, y2, x3, y3, id_1, ...]

Nine entries per detected marker, corners in OpenCV's order (TL, TR, BR, BL), in pixels. The original
truncated the sub-pixel corners toward zero; here they are rounded to the nearest unit and clamped at
0 (truncation biased every position by half a pixel, and a negative corner was undefined).

`tracker/positions_stamped` carries whole pixels with an empty `layout`, exactly the original's
message. `tracker/positions_subpixel` carries the same array with corners in 1/SUBPIXELS px, and says
so in its `layout` (data_offset 2, dimensions `markers` and `CORNER_LABEL`), so that a decoder never
mistakes one for the other: whole pixels lose up to half a pixel per corner, about 1.5° of yaw on a
16 px marker.
"""
import collections
import re

import numpy as np
from std_msgs.msg import MultiArrayDimension, MultiArrayLayout, UInt32MultiArray

from tycho_common.checks import Problem

POSITIONS_TOPIC = 'tracker/positions_stamped'
SUBPIXEL_TOPIC = 'tracker/positions_subpixel'
SUBPIXELS = 256                     # corner units per pixel on SUBPIXEL_TOPIC
CORNER_LABEL = 'id x0 y0 x1 y1 x2 y2 x3 y3, corners in 1/%d px'
HEADER_LENGTH = 2
STRIDE = 9
_UINT32_MAX = 2 ** 32 - 1
_CORNER_LABEL_PATTERN = re.compile('^' + re.escape(CORNER_LABEL).replace('%d', '([1-9][0-9]*)') + '$')

PositionsFrame = collections.namedtuple('PositionsFrame', 'secs nsecs ids corners')
PositionsFrame.__doc__ = """A decoded message: stamp (secs, nsecs), ids (n,) int, corners (n, 4, 2) float
in pixels."""


class MalformedPositions(ValueError):
    """A positions array that does not follow the layout; `kind` names the problem for rate limiting."""

    def __init__(self, kind, text):
        ValueError.__init__(self, text)
        self.kind = kind


def topic_of(subpixel):
    """The tracker topic a consumer reads: sub-pixel corners or the original's whole pixels."""
    return SUBPIXEL_TOPIC if subpixel else POSITIONS_TOPIC


def encode_positions(secs, nsecs, ids, corners, subpixels=1):
    """The `data` list for a frame stamped (secs, nsecs) with markers `ids` and `corners` (n, 4, 2)
    in pixels, corners written in 1/`subpixels` px."""
    ids = np.asarray(ids, np.int64).reshape(-1)
    corners = np.asarray(corners, np.float64).reshape(len(ids), 8)
    body = np.empty((len(ids), STRIDE), np.int64)
    body[:, 0] = ids
    body[:, 1:] = np.clip(np.rint(corners * subpixels), 0, _UINT32_MAX)
    return [int(secs), int(nsecs)] + body.reshape(-1).tolist()


def decode_positions(data, subpixels=1):
    """PositionsFrame of a `data` array whose corners are in 1/`subpixels` px; MalformedPositions if
    its length is not 2 + 9k."""
    n_values = len(data)
    if n_values < HEADER_LENGTH or (n_values - HEADER_LENGTH) % STRIDE:
        raise MalformedPositions('positions length', 'positions_stamped has %d entries; expected 2 + 9k (stamp, then '
                                 'id and four x, y corners per marker)' % n_values)
    body = np.asarray(data[HEADER_LENGTH:], np.int64).reshape(-1, STRIDE)
    corners = body[:, 1:].reshape(-1, 4, 2).astype(np.float64)
    return PositionsFrame(int(data[0]), int(data[1]), body[:, 0].copy(),
                          corners / subpixels if subpixels != 1 else corners)


def positions_message(secs, nsecs, ids, corners, subpixels=1):
    """The UInt32MultiArray of a frame: whole pixels with an empty layout (the original's), or
    corners in 1/`subpixels` px with a layout that says so."""
    message = UInt32MultiArray(data=encode_positions(secs, nsecs, ids, corners, subpixels))
    if subpixels != 1:
        markers = len(message.data) // STRIDE
        message.layout = MultiArrayLayout(dim=[
            MultiArrayDimension(label='markers', size=markers, stride=markers * STRIDE),
            MultiArrayDimension(label=CORNER_LABEL % subpixels, size=STRIDE, stride=STRIDE)],
            data_offset=HEADER_LENGTH)
    return message


def frame_of_message(message):
    """PositionsFrame of a UInt32MultiArray from either topic (the corner unit is read from its
    layout); MalformedPositions for a wrong length or a layout that is neither."""
    dims = message.layout.dim
    if not dims:
        return decode_positions(message.data)
    unit = _CORNER_LABEL_PATTERN.match(dims[-1].label) if len(dims) == 2 else None
    if unit is None or message.layout.data_offset != HEADER_LENGTH:
        raise MalformedPositions('positions layout', 'positions layout %r is not Tycho\'s (expected none, or markers × '
                                 '"%s")' % ([d.label for d in dims], CORNER_LABEL))
    frame = decode_positions(message.data, int(unit.group(1)))
    if dims[0].size != len(frame.ids):
        raise MalformedPositions('positions layout', 'positions layout announces %d markers, data holds %d'
                                 % (dims[0].size, len(frame.ids)))
    return frame


MIN_MARKER_AREA = 9.0    # px²: a 3 × 3 px square; the arena's markers are 16–20 px wide


def usable_markers(frame, width, height):
    """(the frame with its usable markers only, [Problem] for the others) of a decoded frame from an
    image `width` × `height` px: a marker is usable when its corners lie inside the image and form a
    convex quadrilateral of at least MIN_MARKER_AREA px², turning the way OpenCV orders corners (TL,
    TR, BR, BL: clockwise on the image)."""
    corners = frame.corners
    x, y = corners[..., 0], corners[..., 1]
    inside = ((x >= 0) & (x <= width) & (y >= 0) & (y <= height)).all(axis=1)
    edges = np.roll(corners, -1, axis=1) - corners
    turns = edges[..., 0] * np.roll(edges, -1, axis=1)[..., 1] - edges[..., 1] * np.roll(edges, -1, axis=1)[..., 0]
    area = 0.5 * np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y, axis=1)
    square = (turns > 0).all(axis=1) & (area >= MIN_MARKER_AREA)
    problems = []
    for k in np.flatnonzero(~inside):
        problems.append(Problem('corners outside the image', 'tag %d: a corner outside the %d x %d image; marker '
                                'dropped' % (frame.ids[k], width, height)))
    for k in np.flatnonzero(inside & ~square):
        problems.append(Problem('degenerate marker', 'tag %d: corners are not a convex marker of at least %g px² '
                                'in OpenCV\'s order (area %.1f px²); marker dropped' % (frame.ids[k], MIN_MARKER_AREA,
                                                                                     area[k])))
    keep = inside & square
    return frame._replace(ids=frame.ids[keep], corners=frame.corners[keep]), problems
