"""The `tracker/positions_stamped` wire format (std_msgs/UInt32MultiArray `data`): the only encoder
and decoder in Tycho.

    [stamp sec, stamp nsec, id_0, x0, y0, x1, y1, x2, y2, x3, y3, id_1, ...]

Nine entries per detected marker, corners in OpenCV's order (TL, TR, BR, BL), in pixels. The original
truncated the sub-pixel corners toward zero; here they are rounded to the nearest pixel and clamped at
0 (truncation biased every position by half a pixel, and a negative corner was undefined).
"""
import collections

import numpy as np

HEADER_LENGTH = 2
STRIDE = 9
_UINT32_MAX = 2 ** 32 - 1

PositionsFrame = collections.namedtuple('PositionsFrame', 'secs nsecs ids corners')
PositionsFrame.__doc__ = """A decoded message: stamp (secs, nsecs), ids (n,) int, corners (n, 4, 2) float."""


class MalformedPositions(ValueError):
    """A positions_stamped array that does not follow the layout."""


def encode_positions(secs, nsecs, ids, corners):
    """The `data` list for a frame stamped (secs, nsecs) with markers `ids` and `corners` (n, 4, 2)."""
    ids = np.asarray(ids, np.int64).reshape(-1)
    corners = np.asarray(corners, np.float64).reshape(len(ids), 8)
    body = np.empty((len(ids), STRIDE), np.int64)
    body[:, 0] = ids
    body[:, 1:] = np.clip(np.rint(corners), 0, _UINT32_MAX)
    return [int(secs), int(nsecs)] + body.reshape(-1).tolist()


def decode_positions(data):
    """PositionsFrame of a `data` array; MalformedPositions if its length is not 2 + 9k."""
    n_values = len(data)
    if n_values < HEADER_LENGTH or (n_values - HEADER_LENGTH) % STRIDE:
        raise MalformedPositions('positions_stamped has %d entries; expected 2 + 9k (stamp, then '
                                 'id and four x, y corners per marker)' % n_values)
    body = np.asarray(data[HEADER_LENGTH:], np.int64).reshape(-1, STRIDE)
    return PositionsFrame(int(data[0]), int(data[1]), body[:, 0].copy(),
                          body[:, 1:].reshape(-1, 4, 2).astype(np.float64))
