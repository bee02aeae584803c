"""Where to search a frame for markers: around the tags' predicted positions, plus one band of the image
per frame, instead of the whole frame every time.

Each tag seen recently gets a box: its last corners, moved by its speed over the time since, grown by
`margin` px (the thresholding and the marker's white border need room around it). The image is cut into
`bands` horizontal bands overlapping by `overlap` px (more than a marker's side, so a marker on a cut is
wholly in one band); frame k also searches band k mod `bands`. So a tag entering the view, or lost and
reappearing elsewhere, is found within `bands` frames; a tag that keeps being seen is found in every
frame, as by the full-frame search. Boxes that touch are merged (one detector call each, and no tag
found twice).
"""
import numpy as np

Box = tuple   # (x0, y0, x1, y1), pixels, x1 and y1 excluded


class RegionSearch(object):
    """The boxes of each frame and what was found in them; one per camera."""

    def __init__(self, bands=4, margin=24, overlap=64, lost_after=0.5, max_speed=2000.0):
        if bands < 1:
            raise ValueError('bands must be at least 1')
        self.bands, self.margin, self.overlap = bands, margin, overlap
        self.lost_after, self.max_speed = lost_after, max_speed
        self.size = None
        self.frame = 0
        self.tags = {}   # id → (time, corners (4, 2), velocity px/s (2,))

    def band(self, k):
        """Box of band k of the current image."""
        width, height = self.size
        step = height / float(self.bands)
        return (0, max(0, int(k * step) - self.overlap // 2), width,
                min(height, int((k + 1) * step) + self.overlap // 2))

    def boxes(self, t, width, height):
        """The boxes to search in the frame taken at `t` (s) of a width × height image."""
        if self.size != (width, height):
            self.size, self.tags = (width, height), {}
        boxes = [self.band(self.frame % self.bands)]
        for tag, (seen, corners, velocity) in self.tags.items():
            dt = min(max(t - seen, 0.0), self.lost_after)
            moved = corners + velocity * dt
            low = np.minimum(corners.min(axis=0), moved.min(axis=0)) - self.margin
            high = np.maximum(corners.max(axis=0), moved.max(axis=0)) + self.margin
            boxes.append((int(max(0, np.floor(low[0]))), int(max(0, np.floor(low[1]))),
                          int(min(width, np.ceil(high[0]) + 1)), int(min(height, np.ceil(high[1]) + 1))))
        return merged(boxes)

    def update(self, t, ids, corners):
        """What the frame taken at `t` showed: ids (n,), corners (n, 4, 2) in image pixels."""
        self.frame += 1
        for tag, quad in zip(ids.tolist(), np.asarray(corners, np.float64)):
            velocity = np.zeros(2)
            if tag in self.tags:
                seen, previous, _ = self.tags[tag]
                if t > seen:
                    velocity = (quad - previous).mean(axis=0) / (t - seen)
                    speed = np.hypot(*velocity)
                    if speed > self.max_speed:          # a jump (a misread, a tag moved by hand): no prediction
                        velocity = np.zeros(2)
            self.tags[tag] = (t, quad, velocity)
        self.tags = {tag: state for tag, state in self.tags.items() if t - state[0] <= self.lost_after}


def overlap(a, b):
    """Whether boxes a and b overlap or touch."""
    return a[0] <= b[2] and b[0] <= a[2] and a[1] <= b[3] and b[1] <= a[3]


def merged(boxes):
    """The boxes with every group of overlapping or touching ones replaced by their bounding box."""
    boxes = [tuple(b) for b in boxes if b[2] > b[0] and b[3] > b[1]]
    changed = True
    while changed:
        changed = False
        out = []
        for box in boxes:
            for k, other in enumerate(out):
                if overlap(box, other):
                    out[k] = (min(box[0], other[0]), min(box[1], other[1]), max(box[2], other[2]),
                              max(box[3], other[3]))
                    changed = True
                    break
            else:
                out.append(box)
        boxes = out
    return sorted(boxes)


def detect_in_boxes(detect, grey, boxes):
    """(ids, corners) of `detect(image)` run on each box of `grey`, in image pixels; a tag found in two
    boxes (they do not overlap once merged, but a marker can straddle two) is kept once."""
    found_ids, found_corners = [], []
    for x0, y0, x1, y1 in boxes:
        ids, corners = detect(grey[y0:y1, x0:x1])
        if len(ids):
            found_ids.append(ids)
            found_corners.append(corners + np.array([x0, y0], np.float32))
    if not found_ids:
        return np.zeros((0,), np.int64), np.zeros((0, 4, 2), np.float32)
    ids, corners = np.concatenate(found_ids), np.concatenate(found_corners)
    _, first = np.unique(ids, return_index=True)
    keep = np.sort(first)
    return ids[keep], corners[keep]
