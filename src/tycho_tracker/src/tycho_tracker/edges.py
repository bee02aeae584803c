"""Marker corners from the marker's four edges (the tracker's `~edge_refinement`).

OpenCV refines each corner from a few pixels around it; on the arena's 16–20 px markers that leaves
0.3–0.5 px of corner error, about 1° of yaw. Each edge of a marker, though, is a straight dark-to-bright
transition many pixels long: locating it across the edge at many points and intersecting the four
fitted lines gives corners to a few hundredths of a pixel on sharp images and about a fifth of a pixel
on noisy, blurred ones (measured on the simulated arena: docs/figures.md).
"""
import cv2
import numpy as np

EDGE_TRIM = 0.05         # fraction of each edge left out at either end, where the corner rounds it
SAMPLE_SPACING = 1.0     # px between profiles along an edge
PROFILE_STEP = 0.25      # px between samples across an edge
REACH_OF_SIDE = 0.125    # half-length of a profile, as a fraction of the marker side: it stays inside
                         # the black border (1/6 of a 4×4 marker) and the tag's white margin (1/8)
MIN_REACH = 1.0          # px
PASSES = 3               # a blurred edge's transition is wider than a profile: each pass, centred on
                         # the pass before's edges, sees more of it (a truncated transition pulls the
                         # edge towards the profile's middle)


def _edge_lines(grey, corners, length):
    """(points, directions) (n, 4, 2) of the lines fitted to the edges corner k → corner k + 1 (of
    `length` (n, 4) px), and (n, 4) whether each edge had a usable transition."""
    start, end = corners, np.roll(corners, -1, axis=1)
    along = end - start
    unit = along / length[..., None]
    normal = np.stack([unit[..., 1], -unit[..., 0]], axis=-1)
    outward = np.sign(np.einsum('nkj,nkj->nk', normal, (start + end) / 2 - corners.mean(axis=1)[:, None]))
    normal *= np.where(outward == 0, 1.0, outward)[..., None]

    # Each marker's profiles reach as far as its own side allows; all have the same number of samples.
    reach = np.maximum(MIN_REACH, REACH_OF_SIDE * length.mean(axis=1))                       # n
    samples = int(np.ceil(2 * reach.max() / PROFILE_STEP)) + 1
    across = (reach[:, None] * np.linspace(-1.0, 1.0, samples)).astype(np.float32)          # n, k
    count = max(4, int(np.ceil(float(length.mean()) * (1 - 2 * EDGE_TRIM) / SAMPLE_SPACING)))
    fractions = np.linspace(EDGE_TRIM, 1 - EDGE_TRIM, count)
    feet = start[:, :, None] + along[:, :, None] * fractions[None, None, :, None]          # n, 4, m, 2
    # Sample positions (n·4·m, k) per axis, in float32 as remap takes them.
    reach_out = normal[:, :, None, None, :].astype(np.float32) * across[:, None, None, :, None]  # n, 4, 1, k, 2
    positions = (feet[:, :, :, None, :].astype(np.float32) + reach_out).reshape(-1, samples, 2)
    xs, ys = (np.ascontiguousarray(positions[..., axis]) for axis in (0, 1))
    profiles = cv2.remap(grey, xs, ys, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE).astype(np.float32)
    steps = (profiles[:, 1:] - profiles[:, :-1]).reshape(feet.shape[:3] + (samples - 1,))    # n, 4, m, k-1
    # Dark border inside, bright margin outside; an inverted marker has the opposite polarity. (The
    # steps of a profile add up to its last sample less its first.)
    rise = (profiles[:, -1] - profiles[:, 0]).reshape(feet.shape[:3])
    polarity = np.sign(rise.sum(axis=2))
    weights = steps * polarity[..., None, None].astype(np.float32)
    np.maximum(weights, 0, out=weights)
    mass = weights.sum(axis=-1).astype(np.float64)                                          # n, 4, m
    middles = (across[:, :-1] + across[:, 1:]) / 2                                          # n, k-1
    offset = np.einsum('nemk,nk->nem', weights, middles) / np.maximum(mass, 1e-12)
    points = feet + normal[:, :, None] * offset[..., None]

    # Weighted total least squares line through each edge's points.
    total = np.maximum(mass.sum(axis=-1), 1e-12)
    centre = (points * mass[..., None]).sum(axis=2) / total[..., None]
    d = points - centre[:, :, None]
    sxx = (mass * d[..., 0] ** 2).sum(axis=-1)
    syy = (mass * d[..., 1] ** 2).sum(axis=-1)
    sxy = (mass * d[..., 0] * d[..., 1]).sum(axis=-1)
    angle = 0.5 * np.arctan2(2 * sxy, sxx - syy)
    directions = np.stack([np.cos(angle), np.sin(angle)], axis=-1)
    usable = (polarity != 0) & ((mass > 0).sum(axis=-1) >= 3)
    return centre, directions, usable


def read_boxes(corners):
    """(n, 4) int boxes (x0, y0, x1, y1, x1 and y1 excluded) holding every pixel corners_from_edges
    reads for the markers at `corners` (n, 4, 2): each marker's extent grown by the longest profile
    reach (that of the largest marker) once per pass and once more, and a pixel for the interpolation."""
    corners = np.asarray(corners, np.float64).reshape(-1, 4, 2)
    if len(corners) == 0:
        return np.zeros((0, 4), np.int64)
    edge = np.roll(corners, -1, axis=1) - corners
    # Each pass may move a corner by a reach and then read a reach further.
    pad = (PASSES + 1) * max(MIN_REACH, REACH_OF_SIDE * float(np.hypot(edge[..., 0], edge[..., 1]).max())) + 2
    low, high = np.floor(corners.min(axis=1) - pad), np.ceil(corners.max(axis=1) + pad) + 1
    return np.concatenate([low, high], axis=1).astype(np.int64)


def corners_from_edges(grey, corners):
    """Refined corners (n, 4, 2) float64 of markers detected at `corners` (n, 4, 2) in the grey image.

    Corner k is the intersection of the lines fitted to edges k − 1 → k and k → k + 1, refined in
    PASSES passes. A corner whose edges gave no clear transition, or that would move further than a
    profile reaches, keeps its position of the pass before.
    """
    refined = np.asarray(corners, np.float64).reshape(-1, 4, 2)
    for _ in range(PASSES):
        if len(refined) == 0:
            break
        refined = _refined_once(grey, refined)
    return refined


def _refined_once(grey, initial):
    edge = np.roll(initial, -1, axis=1) - initial
    length = np.maximum(np.hypot(edge[..., 0], edge[..., 1]), 1e-9)
    limit = np.maximum(MIN_REACH, REACH_OF_SIDE * length.mean(axis=1))[:, None]
    points, directions, usable = _edge_lines(grey, initial, length)
    p1, d1 = np.roll(points, 1, axis=1), np.roll(directions, 1, axis=1)   # edge k − 1 → k
    cross = d1[..., 0] * directions[..., 1] - d1[..., 1] * directions[..., 0]
    gap = points - p1
    with np.errstate(divide='ignore', invalid='ignore'):
        t = (gap[..., 0] * directions[..., 1] - gap[..., 1] * directions[..., 0]) / cross
    refined = p1 + d1 * t[..., None]
    keep = (usable & np.roll(usable, 1, axis=1) & (np.abs(cross) > 0.5)
            & np.isfinite(refined).all(axis=-1)
            & (np.hypot(*(refined - initial).transpose(2, 0, 1)) <= limit))
    return np.where(keep[..., None], refined, initial)
