"""Where to search a frame for markers: around the tags' predicted positions, plus one band of the image
per frame, instead of the whole frame every time.

Each tag seen in the last `search_lost_for` seconds gets a box: its last corners, moved by its speed
over the time since, grown by `margin` px (room for the thresholding, the marker's white border, a
start or a turn: at 500 px/m and 15 fps an e-puck moves at most 4.5 px per frame (0.13 m/s), a turn at
2 rad/s moves a corner less than 2 px; a tag moved further, by hand, is lost to its box and found
again by the band search). A tag missed in a frame keeps its box for a while: a marker that the
detector finds only in some frames (small, blurred, beside a dark floor joint) is found whenever it
can be, not only when its band comes round (once in `bands` frames, with half the windows).

The image is cut into `bands` horizontal bands overlapping by `overlap` px (more than a marker's
extent with its white border, so a marker on a cut is wholly in one band; markers seen larger than
that widen it); frame k also searches band k mod `bands`, in one cycle of `bands` frames with the
full detector's thresholding windows but the first, in the next with the first one alone (the
image's noise makes each window's pass cost about the same: this halves the band's cost, and each
band still gets every window within two cycles). So a tag entering the view, or lost and
reappearing elsewhere, is found within frames_to_find(bands) = 2 × `bands` frames, most of them
(those the first window finds: 99 % on the simulated arena) within `bands`; a tag that keeps being
seen is found in every frame, as by the full-frame search. The first frame of a stream (a new image
size, or after a pause of more than `lost_after`) is searched whole: a single image sent on its own
is searched as the full search would.

The band is searched on its own; the tags' boxes outside it are copied side by side into one mosaic
(each with a replicated border, so that no edge appears where boxes meet) and searched in one detector
call with a cheaper detector (detect_in_regions). A tag found twice (boxes may overlap) is kept once,
and so is a marker found at one place under two IDs (one_per_place).
"""
import math

import cv2
import numpy as np

# Boxes are (x0, y0, x1, y1) in pixels, x1 and y1 excluded.
MOSAIC_WIDTH = 1024   # px, rows of boxes in the mosaic
TILE_BORDER = 8       # px of replicated border around each box: more than the thresholding's reach
CUT_MARGIN = 2.0      # px: a marker with a corner this close to a band's or box's inner side is cut by it
ALL, OTHERS, FIRST = 'all', 'others', 'first'   # the thresholding windows a band is searched with


def frames_to_find(bands):
    """Frames within which the region search finds a tag that came into view (the stated bound)."""
    return 2 * bands


class RegionSearch(object):
    """The band and boxes of each frame and what was found in them; one per camera."""

    def __init__(self, bands, margin=12, overlap=40, lost_after=0.5, search_lost_for=2.0, max_speed=2000.0):
        if bands < 1:
            raise ValueError('bands must be at least 1')
        self.bands, self.margin, self.overlap = bands, margin, overlap
        self.lost_after, self.search_lost_for, self.max_speed = lost_after, search_lost_for, max_speed
        self.size = None
        self.frame = 0
        self.last_time = -float('inf')
        self.largest = 0.0   # px, the largest marker extent seen lately
        self.tags = {}       # id → (time, corners (4, 2), velocity (vx, vy) px/s, centre (x, y) px)

    def band(self, k):
        """Box of band k of the current image."""
        width, height = self.size
        step = height / float(self.bands)
        overlap = max(self.overlap, int(math.ceil(1.5 * self.largest)))
        return (0, max(0, int(k * step) - overlap // 2), width, min(height, int((k + 1) * step) + overlap // 2))

    def boxes(self, t, width, height):
        """(band, windows, [(tag id, its box) for the boxes not inside the band]) to search in the frame
        taken at `t` (s) of a width × height image; `windows`: the thresholding windows to search the
        band with, ALL (the whole image, a new stream), OTHERS (all but the first) or FIRST."""
        if self.size != (width, height) or not 0 <= t - self.last_time <= self.lost_after:
            self.size, self.tags, self.largest, self.frame = (width, height), {}, 0.0, 0
            return (0, 0, width, height), ALL, []
        band = self.band(self.frame % self.bands)
        windows = OTHERS if (self.frame // self.bands) % 2 == 0 else FIRST
        if not self.tags:
            return band, windows, []
        tags = sorted(self.tags)
        seen = np.array([self.tags[tag][0] for tag in tags])
        corners = np.array([self.tags[tag][1] for tag in tags])
        velocity = np.array([self.tags[tag][2] for tag in tags])
        dt = np.clip(t - seen, 0.0, self.search_lost_for)
        moved = corners + velocity[:, None, :] * dt[:, None, None]
        low = np.floor(np.minimum(corners.min(axis=1), moved.min(axis=1)) - self.margin)
        high = np.ceil(np.maximum(corners.max(axis=1), moved.max(axis=1)) + self.margin) + 1
        x0, y0 = np.maximum(0, low[:, 0]).astype(int), np.maximum(0, low[:, 1]).astype(int)
        x1, y1 = np.minimum(width, high[:, 0]).astype(int), np.minimum(height, high[:, 1]).astype(int)
        boxes = []
        for tag, box in zip(tags, zip(x0.tolist(), y0.tolist(), x1.tolist(), y1.tolist())):
            if box[2] > box[0] and box[3] > box[1] and not inside(box, band):
                boxes.append((tag, box))
        return band, windows, boxes

    def predicted(self, t, found):
        """(ids (m,), corners (m, 4, 2)) of the tags seen in the last `lost_after` s but not among
        `found` (ids of this frame), where their last corners moved by their speed put them at `t`,
        wholly inside the image."""
        width, height = self.size
        found = set(found.tolist())
        missed = [tag for tag, state in sorted(self.tags.items())
                  if tag not in found and 0 <= t - state[0] <= self.lost_after]
        quads = np.array([self.tags[tag][1] + np.multiply(self.tags[tag][2], t - self.tags[tag][0])
                          for tag in missed], np.float64).reshape(-1, 4, 2)
        inside_image = ((quads >= 0) & (quads <= (width - 1, height - 1))).all(axis=(1, 2))
        return np.array(missed, np.int64)[inside_image], quads[inside_image]

    def update(self, t, ids, corners):
        """What the frame taken at `t` showed: ids (n,), corners (n, 4, 2) in image pixels."""
        self.frame += 1
        self.last_time = t
        corners = np.asarray(corners, np.float64).reshape(-1, 4, 2)
        extent = (corners.max(axis=1) - corners.min(axis=1)).max() if len(corners) else 0.0
        self.largest = max(float(extent), 0.9 * self.largest)
        # Per tag in plain floats: numpy's per-call cost would be most of the work for 2-element vectors.
        for tag, quad, (x, y) in zip(ids.tolist(), corners, corners.mean(axis=1).tolist()):
            velocity = (0.0, 0.0)
            previous = self.tags.get(tag)
            if previous is not None and t > previous[0]:
                dt = t - previous[0]
                velocity = ((x - previous[3][0]) / dt, (y - previous[3][1]) / dt)
                if math.hypot(*velocity) > self.max_speed:   # a jump (a misread, a tag moved by hand): no prediction
                    velocity = (0.0, 0.0)
            self.tags[tag] = (t, quad, velocity, (x, y))
        self.tags = {tag: state for tag, state in self.tags.items() if t - state[0] <= self.search_lost_for}


def inside(box, other):
    """Whether `box` lies wholly within `other`."""
    return other[0] <= box[0] and other[1] <= box[1] and box[2] <= other[2] and box[3] <= other[3]


def mosaic_layout(sizes, width=MOSAIC_WIDTH, border=TILE_BORDER):
    """([(x, y)] where each (w, h) box's pixels go in the mosaic, (mosaic width, height)): boxes in rows
    left to right, each inside its own `border`."""
    places, x, y, row, widest = [], 0, 0, 0, 0
    for w, h in sizes:
        tile_w, tile_h = w + 2 * border, h + 2 * border
        if x and x + tile_w > width:
            x, y, row = 0, y + row, 0
        places.append((x + border, y + border))
        x += tile_w
        row, widest = max(row, tile_h), max(widest, x)
    return places, (widest, y + row)


def detect_in_mosaic(detect, grey, boxes, border=TILE_BORDER):
    """(ids, corners in image pixels) of one detect(image, frame side) call (a MarkerDetector.detect)
    on the boxes of `grey` side by side."""
    if not boxes:
        return np.zeros((0,), np.int64), np.zeros((0, 4, 2), np.float32)
    places, (width, height) = mosaic_layout([(b[2] - b[0], b[3] - b[1]) for b in boxes], border=border)
    mosaic = np.zeros((height, width), np.uint8)
    image_height, image_width = grey.shape
    for (x0, y0, x1, y1), (x, y) in zip(boxes, places):
        tile = cv2.copyMakeBorder(grey[y0:y1, x0:x1], border, border, border, border, cv2.BORDER_REPLICATE)
        # Where the box ends at the image's edge, the image ends: a bright border (what thresholding
        # leaves outside an image), not a marker's black edge drawn on.
        if x0 == 0:
            tile[:, :border] = 255
        if y0 == 0:
            tile[:border, :] = 255
        if x1 == image_width:
            tile[:, -border:] = 255
        if y1 == image_height:
            tile[-border:, :] = 255
        mosaic[y - border:y + (y1 - y0) + border, x - border:x + (x1 - x0) + border] = tile
    ids, corners = detect(mosaic, max(grey.shape))
    ids, corners = np.asarray(ids, np.int64).reshape(-1), np.asarray(corners, np.float32).reshape(-1, 4, 2)
    # Which box each marker's centre lies in, then the marker moved from the mosaic to that box.
    boxes, places = np.array(boxes, np.float32).reshape(-1, 4), np.array(places, np.float32).reshape(-1, 2)
    centres = corners.mean(axis=1)[:, None, :]
    low, high = places[None], (places + boxes[:, 2:] - boxes[:, :2])[None]
    holds = ((centres >= low) & (centres < high)).all(axis=2)
    tile = holds.argmax(axis=1)
    found = holds.any(axis=1)
    ids, corners, tile = ids[found], corners[found], tile[found]
    corners = corners + (boxes[tile, :2] - places[tile])[:, None, :]
    return within(ids, corners, boxes[tile], image_width, image_height)


def within(ids, corners, box, width, height, margin=CUT_MARGIN):
    """The markers (ids, corners in image pixels) found in `box` (x0, y0, x1, y1), or each in its own
    box (an (n, 4) array), of a width × height image that are not cut by it: none of their corners
    within `margin` px of a side of the box inside the image (a marker cut by the side of a band or
    box can still be detected, with a corner on that side)."""
    corners = np.asarray(corners, np.float32).reshape(-1, 4, 2)
    x, y = corners[..., 0], corners[..., 1]
    box = np.asarray(box, np.float32).reshape(-1, 4)
    x0, y0, x1, y1 = (box[:, k:k + 1] for k in range(4))
    cut = (((x0 > 0) & (x < x0 + margin)) | ((y0 > 0) & (y < y0 + margin))
           | ((x1 < width) & (x > x1 - 1 - margin)) | ((y1 < height) & (y > y1 - 1 - margin))).any(axis=1)
    return np.asarray(ids, np.int64).reshape(-1)[~cut], corners[~cut]


def detect_in_box(detect, grey, box):
    """(ids, corners in image pixels) of detect(image, frame side) on `box` of `grey`, less the markers
    it cuts."""
    x0, y0, x1, y1 = box
    ids, corners = detect(grey[y0:y1, x0:x1], max(grey.shape))
    corners = np.asarray(corners, np.float32).reshape(-1, 4, 2) + np.array([x0, y0], np.float32)
    return within(ids, corners, box, grey.shape[1], grey.shape[0])


def detect_in_regions(detect, grey, band, tag_boxes, quick_detect=None, band_detect=None):
    """(ids, corners) found in the band (with `band_detect`, by default `detect`) and in the boxes
    [(tag id, box)] of `grey`, in image pixels, each ID once. With `quick_detect` (a detector with one
    thresholding pass instead of several, several times cheaper) the boxes are searched with it first,
    in one mosaic, and only the boxes whose tag it missed are searched again with `detect`, each on
    its own: every tag is found as `detect` finds it."""
    found = [detect_in_box(band_detect or detect, grey, band)]
    boxes = [box for _, box in tag_boxes]
    if quick_detect is not None and boxes:
        found.append(detect_in_mosaic(quick_detect, grey, boxes))
        seen = set(np.asarray(found[-1][0]).reshape(-1).tolist())
        boxes = [box for tag, box in tag_boxes if tag not in seen]
    found += [detect_in_box(detect, grey, box) for box in boxes]   # few: each on its own, as the full search sees it
    ids = np.concatenate([np.asarray(i, np.int64).reshape(-1) for i, _ in found])
    corners = np.concatenate([np.asarray(c, np.float32).reshape(-1, 4, 2) for _, c in found])
    _, first = np.unique(ids, return_index=True)
    keep = np.sort(first)
    return one_per_place(ids[keep], corners[keep], {tag for tag, _ in tag_boxes})


def one_per_place(ids, corners, tracked):
    """(ids, corners) with each marker once: two searches that overlap can decode one marker as two IDs
    (error correction reads one of them wrong). Of two detections at one place, the ID being tracked
    there (`tracked`) is kept; if neither or both are, both go — nothing tells which is right."""
    if len(ids) < 2:
        return ids, corners
    centres = corners.mean(axis=1)
    side = np.hypot(*(corners[:, 1] - corners[:, 0]).T)
    close = np.hypot(*(centres[:, None] - centres[None]).transpose(2, 0, 1)) < 0.3 * np.minimum(side[:, None], side[None])
    np.fill_diagonal(close, False)
    drop = np.zeros(len(ids), bool)
    for a, b in zip(*np.nonzero(np.triu(close))):
        known = [ids[a] in tracked, ids[b] in tracked]
        if known == [True, False]:
            drop[b] = True
        elif known == [False, True]:
            drop[a] = True
        else:
            drop[[a, b]] = True
    return ids[~drop], corners[~drop]
