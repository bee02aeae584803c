"""The transformer calibration board (the original's): nine tags, one at the centre, eight on a circle.

The board defines the arena frame: origin on the floor below the centre tag, +x towards tag 17, +y
towards tag 23, z up. The eight outer tags sit `GRID_DIM` from the centre (diagonal ones too),
anticlockwise every 45° starting on +x, each turned as the board. The board stands on a 14 cm column,
at e-puck tag height (`BOARD_HEIGHT`).
"""
import math

import numpy as np

#: Centre tag first, then the outer tags anticlockwise from +x (0°, 45°, …, 315°).
CALIBRATION_TAG_IDS = (38, 17, 37, 23, 31, 40, 22, 10, 45)
CENTRE_TAG_ID = CALIBRATION_TAG_IDS[0]
OUTER_TAG_IDS = CALIBRATION_TAG_IDS[1:]
#: Distance from the centre tag to each outer tag, metres.
GRID_DIM = 0.15
#: Height of the board's tags above the floor, metres.
BOARD_HEIGHT = 0.14
#: Side of a printed marker (black border included) on the board and on the robots, metres.
MARKER_SIZE = 0.04


def marker_corners_local(side=MARKER_SIZE):
    """(4, 2) corners of a marker of `side` centred at the origin, turned 0: OpenCV's order — the printed
    marker's top left, top right, bottom right, bottom left — with its top edge towards +y, left to
    right along +x (so a tag's yaw is the direction of its corner 0 → corner 1 edge)."""
    half = side / 2.0
    return np.array([[-half, half], [half, half], [half, -half], [-half, -half]])


def board_tag_positions(grid_dim=GRID_DIM):
    """{tag id: (x, y)} of the board's tags in the arena frame, metres."""
    positions = {CENTRE_TAG_ID: (0.0, 0.0)}
    for k, tag_id in enumerate(OUTER_TAG_IDS):
        angle = k * math.pi / 4
        positions[tag_id] = (grid_dim * math.cos(angle), grid_dim * math.sin(angle))
    return positions

