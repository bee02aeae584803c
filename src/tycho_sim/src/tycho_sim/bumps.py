"""Cameras that move during a run, as a bumped camera or a sagging mount does: each bump moves one
camera, from its start on, by an offset of its layout pose — position (m), yaw and tilt (rad) —
at once, or steadily over `ramp` seconds (a drift)."""
import collections

import numpy as np

from tycho_common.checks import finite_numbers

Bump = collections.namedtuple('Bump', 'camera start offset ramp')
Bump.__doc__ = """camera index; start (simulated s since the start); offset (dx, dy, dz, dyaw, dtilt_x,
dtilt_y); ramp (s over which the offset is reached; 0: at once)."""
#: How far a camera's offset may lag its schedule before its picture is redrawn (m, rad): a drift
#: moves in steps this small.
STEP = (2e-5, 2e-5, 2e-5, 2e-6, 2e-6, 2e-6)


def bumps_problem(value):
    """Why `value` is not a list of [camera index, start s, dx, dy, dz, dyaw, dtilt_x, dtilt_y, ramp s],
    or None."""
    for entry in value:
        if not (isinstance(entry, list) and len(entry) == 9 and isinstance(entry[0], int)
                and not isinstance(entry[0], bool) and entry[0] >= 0 and finite_numbers(entry[1:], 8)
                and entry[8] >= 0 and max(abs(v) for v in entry[2:5]) <= 1.0 and max(abs(v) for v in entry[5:8]) <= 0.5):
            return ('must be a list of [camera index, start s, dx, dy, dz (m, within 1), dyaw, dtilt_x, dtilt_y '
                    '(rad, within 0.5), ramp s (0: at once)]')
    return None


def bumps_from_values(value):
    return [Bump(int(e[0]), float(e[1]), tuple(float(v) for v in e[2:8]), float(e[8])) for e in value]


def camera_offset(bumps, camera, time):
    """The offset (6,) of camera index `camera` at simulated `time`: every bump of it so far, a ramping
    one in proportion."""
    offset = np.zeros(6)
    for bump in bumps:
        if bump.camera == camera and time >= bump.start:
            share = 1.0 if bump.ramp <= 0 else min(1.0, (time - bump.start) / bump.ramp)
            offset += share * np.asarray(bump.offset)
    return offset
