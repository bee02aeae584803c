"""Whether the marker at given corners is a given ID: the image there compared with every marker's
printed pattern (the tracker's `~verify_missed`).

OpenCV decodes a marker by thresholding each of its cells; on a small, blurred marker turned near 45°
(15 px, cells 2.5 px wide) a white cell between black ones blurs to grey and one or two bits read
wrong, so a tag that stays in view can go unfound for seconds. Knowing where a tag that was just seen
should be (its corners refined on its edges), the whole patch can instead be compared with each ID's
pattern, blurred as the camera blurs it: the right pattern matches far better than any other even where
the bits cannot be read one by one.
"""
import cv2
import numpy as np

from tycho_common import aruco

SAMPLES_PER_CELL = 4
MARGIN_CELLS = 0.5     # of the tag's white margin around the marker's black border (it is 0.75 cell)
BLUR_CELLS = 0.3       # the patterns' Gaussian blur, in cells: about the camera's on the arena's markers
MIN_MATCH = 0.85       # normalised correlation with the ID's pattern
MIN_LEAD = 0.03        # over the best other pattern (another ID, or this one turned)


class MarkerPatterns(object):
    """Every ID's pattern in its four turns, blurred and normalised, sampled like `_patch`."""

    def __init__(self, dictionary_name):
        dictionary = aruco.get_dictionary(dictionary_name)
        count = aruco.dictionary_size(dictionary)
        cells = int(dictionary.markerSize) + 2                     # with the black border
        self.cells = cells
        side = int(round((cells + 2 * MARGIN_CELLS) * SAMPLES_PER_CELL))
        margin = int(round(MARGIN_CELLS * SAMPLES_PER_CELL))
        patterns = []
        for marker_id in range(count):
            picture = np.ones((side, side), np.float32)
            bits = (aruco.marker_image(dictionary, marker_id, cells) > 127).astype(np.float32)
            picture[margin:side - margin, margin:side - margin] = np.kron(
                bits, np.ones((SAMPLES_PER_CELL, SAMPLES_PER_CELL), np.float32))
            for turn in range(4):
                blurred = cv2.GaussianBlur(np.rot90(picture, -turn).copy(), (0, 0), BLUR_CELLS * SAMPLES_PER_CELL)
                patterns.append(_normalised(blurred.ravel()))
        self.patterns = np.array(patterns, np.float32)            # (count · 4, samples)
        # Where each sample lies in the marker's own frame (0 … cells from its first corner).
        along = (np.arange(side) + 0.5) / SAMPLES_PER_CELL - MARGIN_CELLS
        self.samples = np.array([(x, y) for y in along for x in along], np.float32)

    def _patch(self, grey, quad):
        square = np.float32([[0, 0], [self.cells, 0], [self.cells, self.cells], [0, self.cells]])
        homography = cv2.getPerspectiveTransform(square, np.float32(quad))
        points = cv2.perspectiveTransform(self.samples[None], homography)[0]
        values = cv2.remap(grey, points[:, 0].reshape(1, -1), points[:, 1].reshape(1, -1), cv2.INTER_LINEAR,
                           borderMode=cv2.BORDER_REPLICATE)
        return _normalised(values.ravel().astype(np.float32))

    def matches(self, grey, quads, ids):
        """(n,) bool: whether each quad (n, 4, 2; OpenCV's corner order) of the grey image shows marker
        ids[k] the right way round, clearly better than any other pattern."""
        out = np.zeros(len(ids), bool)
        for k, (quad, marker_id) in enumerate(zip(np.asarray(quads, np.float64).reshape(-1, 4, 2), ids)):
            if not np.isfinite(quad).all():
                continue
            scores = self.patterns @ self._patch(grey, quad)
            expected = 4 * int(marker_id)
            if not 0 <= expected < len(scores):
                continue
            others = np.delete(scores, expected)
            out[k] = scores[expected] >= MIN_MATCH and scores[expected] - others.max() >= MIN_LEAD
        return out


def _normalised(values):
    centred = values - values.mean()
    norm = float(np.linalg.norm(centred))
    return centred / norm if norm > 1e-6 else centred
