"""Ground truth drawn over a camera frame, to look at."""
import cv2
import numpy as np


def draw_ground_truth(frame, truths, camera_name):
    """A copy of `frame` with every tag `camera_name` sees outlined (corner 0 marked) and labelled."""
    out = frame.copy()
    for truth in truths:
        corners = truth.corners.get(camera_name)
        if corners is None:
            continue
        points = np.round(corners * 4).astype(np.int32)   # 2 fractional bits
        cv2.polylines(out, [points], True, (0, 0, 255), 1, cv2.LINE_AA, shift=2)
        cv2.circle(out, tuple(int(v) for v in points[0]), 8, (0, 255, 255), -1, cv2.LINE_AA, shift=2)
        x, y = corners.max(axis=0)
        cv2.putText(out, str(truth.tag_id), (int(x) + 2, int(y) + 2), cv2.FONT_HERSHEY_SIMPLEX, 0.5,
                    (0, 0, 255), 1, cv2.LINE_AA)
    return out
