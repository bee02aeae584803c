"""Plane geometry shared by the nodes: which points lie in a camera's view."""
import numpy as np


def inside_convex(points, polygon, margin=0.0):
    """(k,) bool: which of `points` (k, 2) lie inside the convex `polygon` (m, 2; vertices in either
    turning order) or less than `margin` outside it."""
    points = np.asarray(points, np.float64).reshape(-1, 2)
    polygon = np.asarray(polygon, np.float64).reshape(-1, 2)
    start, end = polygon, np.roll(polygon, -1, axis=0)
    edge = end - start
    length = np.maximum(np.hypot(edge[:, 0], edge[:, 1]), 1e-300)
    turning = np.sign(np.sum(start[:, 0] * end[:, 1] - end[:, 0] * start[:, 1])) or 1.0
    # Signed distance of every point to every edge's line, positive on the polygon's side.
    offset = points[:, None, :] - start[None]
    distance = turning * (edge[None, :, 0] * offset[..., 1] - edge[None, :, 1] * offset[..., 0]) / length
    return np.all(distance >= -margin, axis=1) & np.isfinite(points).all(axis=1)


def convex_polygon(polygon):
    """Whether `polygon` (m, 2) is a finite convex polygon with at least 3 vertices and a non-zero area."""
    polygon = np.asarray(polygon, np.float64)
    if polygon.ndim != 2 or polygon.shape[1] != 2 or len(polygon) < 3 or not np.isfinite(polygon).all():
        return False
    edge = np.roll(polygon, -1, axis=0) - polygon
    turns = edge[:, 0] * np.roll(edge, -1, axis=0)[:, 1] - edge[:, 1] * np.roll(edge, -1, axis=0)[:, 0]
    return bool(np.all(turns > 0) or np.all(turns < 0))
