"""A marker's printed pattern against the image: whether the marker at given corners is a given ID
(the tracker's `~verify_missed`), and where its centre is (`~fit_centres`).

OpenCV decodes a marker by thresholding each of its cells; on a small, blurred marker turned near 45°
(15 px, cells 2.5 px wide) a white cell between black ones blurs to grey and one or two bits read
wrong, so a tag that stays in view can go unfound for seconds. Knowing where a tag that was just seen
should be (its corners refined on its edges), the whole patch can instead be compared with each ID's
pattern, blurred as the camera blurs it: the right pattern matches far better than any other even where
the bits cannot be read one by one.

The centre: the corners found on the outer edges put a marker's centre 0.06–0.09 px RMS from the
truth on the simulated cameras (raw Bayer images through image_proc, default realism), with a bias
per marker of up to 0.1 px that stays while the marker stands: a blurred edge's profile takes in the
inner cells next to the border, whose pattern differs per ID, and the demosaicing blurs each pixel
differently by its place in the Bayer mosaic. Over a calibration board of nine tags such biases set a
high camera's height a millimetre off. Matching the whole pattern instead — the patch shifted until it
fits the ID's blurred pattern (Gauss–Newton on the shift, with the patch's brightness and contrast) —
gives 0.024–0.030 px: a shift found by correlating two pictures of the same pattern is not biased by a
difference in their (symmetric) blur, so the template's blur need not be the camera's.
"""
import cv2
import numpy as np

from tycho_common import aruco

SAMPLES_PER_CELL = 4
MARGIN_CELLS = 0.5     # of the tag's white margin around the marker's black border (it is 0.75 cell)
BLUR_CELLS = 0.3       # the patterns' Gaussian blur, in cells: about the camera's on the arena's markers
MIN_MATCH = 0.85       # normalised correlation with the ID's pattern
MIN_LEAD = 0.03        # over the best other pattern (another ID, or this one turned)
CENTRE_ITERATIONS = 2
MAX_CENTRE_SHIFT = 0.5  # px: a fit that would move a marker further is not trusted (occluded, misread)
MIN_CENTRE_MATCH = 0.8  # correlation of the shifted patch with its pattern for the shift to be kept


class MarkerPatterns(object):
    """Every ID's pattern in its four turns, blurred and normalised, sampled like `_patch`."""

    def __init__(self, dictionary_name):
        dictionary = aruco.get_dictionary(dictionary_name)
        count = aruco.dictionary_size(dictionary)
        cells = int(dictionary.markerSize) + 2                     # with the black border
        self.cells = cells
        side = int(round((cells + 2 * MARGIN_CELLS) * SAMPLES_PER_CELL))
        margin = int(round(MARGIN_CELLS * SAMPLES_PER_CELL))
        patterns, gradients = [], []
        for marker_id in range(count):
            picture = np.ones((side, side), np.float32)
            bits = (aruco.marker_image(dictionary, marker_id, cells) > 127).astype(np.float32)
            picture[margin:side - margin, margin:side - margin] = np.kron(
                bits, np.ones((SAMPLES_PER_CELL, SAMPLES_PER_CELL), np.float32))
            for turn in range(4):
                blurred = cv2.GaussianBlur(np.rot90(picture, -turn).copy(), (0, 0), BLUR_CELLS * SAMPLES_PER_CELL)
                patterns.append(_normalised(blurred.ravel()))
                if turn == 0:       # d/dx, d/dy per cell of the normalised pattern
                    dy, dx = np.gradient(patterns[-1].reshape(side, side), 1.0 / SAMPLES_PER_CELL)
                    gradients.append(np.stack([dx.ravel(), dy.ravel()], axis=-1))
        self.patterns = np.array(patterns, np.float32)            # (count · 4, samples)
        self.gradients = np.array(gradients, np.float32)          # (count, samples, 2)
        # Where each sample lies in the marker's own frame (0 … cells from its first corner).
        along = (np.arange(side) + 0.5) / SAMPLES_PER_CELL - MARGIN_CELLS
        self.samples = np.array([(x, y) for y in along for x in along], np.float32)
        self.samples_homogeneous = np.concatenate([self.samples, np.ones((len(self.samples), 1), np.float32)], axis=1)

    def _sampled_at(self, quads):
        """(homographies (m, 3, 3) from the marker's own frame to the image, and the samples' image
        x and y (m, samples) float32) of `quads` (m, 4, 2); NaN for a degenerate quad."""
        homographies = _square_to_quads(quads) @ np.diag([1.0 / self.cells, 1.0 / self.cells, 1.0])
        projected = np.matmul(self.samples_homogeneous, homographies.astype(np.float32).transpose(0, 2, 1))
        with np.errstate(invalid='ignore', divide='ignore'):
            return homographies, projected[..., 0] / projected[..., 2], projected[..., 1] / projected[..., 2]

    def _patch(self, grey, quad):
        _, along_x, along_y = self._sampled_at(quad[None])
        values = cv2.remap(grey, along_x, along_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        return _normalised(values.ravel().astype(np.float32))

    def centres_fitted(self, grey, quads, ids):
        """`quads` (n, 4, 2) of markers `ids` each shifted so that the grey image there best fits its
        ID's pattern; a marker whose fit fails (off the image, not its pattern, a shift beyond
        MAX_CENTRE_SHIFT) keeps its quad."""
        quads = np.array(quads, np.float64).reshape(-1, 4, 2)
        ids = np.asarray(ids, np.int64).reshape(-1)
        valid = np.isfinite(quads).all(axis=(1, 2)) & (ids >= 0) & (ids < len(self.gradients))
        if not valid.any():
            return quads
        index = np.flatnonzero(valid)
        homographies, along_x, along_y = self._sampled_at(quads[index])
        middle = homographies @ np.array([self.cells / 2.0, self.cells / 2.0, 1.0])
        with np.errstate(invalid='ignore', divide='ignore'):      # a degenerate quad: NaN, not kept
            # How the image moves per cell of the pattern, at the marker's centre.
            centre = middle[:, :2] / middle[:, 2:]
            jacobians = ((homographies[:, :2, :2] - centre[:, :, None] * homographies[:, 2, None, :2])
                         / middle[:, 2, None, None])
        gradients = np.matmul(self.gradients[ids[index]], _inverses(jacobians).astype(np.float32))
        gradients = gradients.transpose(0, 2, 1).copy()                           # (m, 2, samples)
        patterns = self.patterns[4 * ids[index]][:, None, :]                        # (m, 1, samples)
        # Gauss–Newton on the shift: the image's slope is the contrast times the pattern's gradient, so
        # the normal matrix is the contrast² times the gradients' (the same every iteration).
        inverse = _inverses(np.matmul(gradients, gradients.transpose(0, 2, 1)).astype(np.float64))
        along_pattern = np.matmul(gradients, patterns.transpose(0, 2, 1))[..., 0]
        along_flat = gradients.sum(axis=2)
        shift = np.zeros((len(index), 2))
        for _ in range(CENTRE_ITERATIONS):
            moved = shift.astype(np.float32)
            values = cv2.remap(grey, along_x + moved[:, :1], along_y + moved[:, 1:], cv2.INTER_LINEAR,
                               borderMode=cv2.BORDER_REPLICATE).astype(np.float32)[..., None]   # (m, samples, 1)
            mean = values.mean(axis=1)
            contrast = np.matmul(patterns, values)[:, 0]                   # the pattern is centred, unit norm
            slope_residual = (np.matmul(gradients, values)[..., 0] - mean * along_flat
                              - contrast * along_pattern).astype(np.float64)
            with np.errstate(invalid='ignore', divide='ignore'):
                shift -= np.matmul(inverse, slope_residual[..., None])[..., 0] / contrast
        squares = np.matmul(values.transpose(0, 2, 1), values)[:, 0, 0]
        spread = np.sqrt(np.maximum(squares - len(self.samples) * mean[:, 0] ** 2, 0.0))
        with np.errstate(invalid='ignore', divide='ignore'):
            match = contrast[:, 0] / spread
        kept = (np.isfinite(shift).all(axis=1) & (np.hypot(shift[:, 0], shift[:, 1]) <= MAX_CENTRE_SHIFT)
                & (match >= MIN_CENTRE_MATCH))
        quads[index[kept]] += shift[kept, None, :]
        return quads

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


def _square_to_quads(quads):
    """(n, 3, 3) homographies taking the unit square's corners (0, 0), (1, 0), (1, 1), (0, 1) to each
    quad's (n, 4, 2), in closed form."""
    (x0, y0), (x1, y1), (x2, y2), (x3, y3) = np.moveaxis(quads, (1, 2), (0, 1))
    dx1, dx2, dx3 = x1 - x2, x3 - x2, x0 - x1 + x2 - x3
    dy1, dy2, dy3 = y1 - y2, y3 - y2, y0 - y1 + y2 - y3
    with np.errstate(invalid='ignore', divide='ignore'):
        den = dx1 * dy2 - dx2 * dy1
        g, h = (dx3 * dy2 - dx2 * dy3) / den, (dx1 * dy3 - dx3 * dy1) / den
    rows = [[x1 - x0 + g * x1, x3 - x0 + h * x3, x0], [y1 - y0 + g * y1, y3 - y0 + h * y3, y0],
            [g, h, np.ones_like(g)]]
    return np.moveaxis(np.array(rows), (0, 1), (1, 2))


def _inverses(matrices):
    """(n, 2, 2) inverses of (n, 2, 2) matrices (NaN where singular)."""
    a, b, c, d = matrices[:, 0, 0], matrices[:, 0, 1], matrices[:, 1, 0], matrices[:, 1, 1]
    with np.errstate(invalid='ignore', divide='ignore'):
        det = a * d - b * c
        return np.stack([np.stack([d, -b], -1), np.stack([-c, a], -1)], 1) / det[:, None, None]


def _normalised(values):
    centred = values - values.mean()
    norm = float(np.linalg.norm(centred))
    return centred / norm if norm > 1e-6 else centred
