"""What the tracker node does with one image, and its parameters."""
import numpy as np

from tycho_common.checks import STAMP_PARAMS
from tycho_common.health import CAMERA_HEALTH_PARAMS, DIAGNOSTIC_PARAMS
from tycho_common.params import Param, one_of, positive, read_params
from tycho_common import aruco
from tycho_common.images import GreyFrame
from tycho_tracker.edges import corners_from_edges, read_boxes
from tycho_common.positions import corners_message, positions_message
from tycho_tracker.patterns import MarkerPatterns
from tycho_tracker.regions import ALL, FIRST, OTHERS, RegionSearch, detect_in_box, detect_in_regions


def _dictionary(name):
    try:
        aruco.get_dictionary(name)
    except ValueError as error:
        return str(error)
    return None


def share(value):
    return None if 0 < value <= 1 else 'must be in (0, 1]'


TRACKER_PARAMS = (
    Param('crop', False, bool, 'true: track only the region of interest: image_cropped (the cropper\'s output), '
          'or camera/image_rect masked here with ~crop_file; false: all of camera/image_rect'),
    Param('crop_file', '', str, 'with ~crop: the cropper\'s polygon file (point_<k>: [x, y]) to mask the images '
          'with in this process; empty: read image_cropped'),
    Param('dictionary', aruco.DEFAULT_DICTIONARY, str, 'OpenCV predefined ArUco dictionary', _dictionary),
    Param('edge_refinement', False, bool, 'true: refine each marker\'s corners from lines fitted to its '
          'four edges (about 10 times closer than OpenCV\'s corner refinement on small markers); false: '
          'OpenCV\'s corners, as the original'),
    Param('search', 'regions', str, 'regions: around each tag\'s predicted position, plus one of ~search_bands '
          'bands of the image per frame (a new tag is found within 2 × ~search_bands frames, most within '
          '~search_bands); full: the whole image every frame, as the original', one_of('regions', 'full')),
    Param('search_bands', 8, int, 'with ~search regions: bands the image is cut into, one searched per frame, '
          'in alternate cycles with the detector\'s first thresholding window alone and with its others',
          positive),
    Param('verify_missed', True, bool, 'with ~edge_refinement and ~search regions: a tag seen in the last 0.5 s '
          'that detection misses is looked for where its speed puts it, its corners refined on its edges, and '
          'kept if the image there matches its ID\'s printed pattern far better than any other (small '
          'markers turned near 45° are found again in the frames whose bits OpenCV cannot read)'),
    Param('fit_centres', True, bool, 'with ~edge_refinement: each marker shifted until the image fits its ID\'s '
          'printed pattern (its centre 3 times closer to the truth than the edges alone put it: the edges '
          'of a small blurred marker lean towards its inner cells, differently for each ID)'),
    Param('opencv_threads', 1, int, 'threads OpenCV may use for detection: one keeps each camera\'s tracker '
          'to its share of the machine (three trackers share the cores)', positive),
    Param('max_cpu_share', 0.8, float, 'fraction of one core the tracker\'s processing may take, averaged per '
          'image; a costly image (noise) makes it skip the next ones instead (a 15 fps camera needs less)',
          share),
) + STAMP_PARAMS + CAMERA_HEALTH_PARAMS + DIAGNOSTIC_PARAMS

DETECTOR_PARAMETERS_DOC = ('any field of OpenCV\'s aruco DetectorParameters, as a private parameter of '
                           'the same name (e.g. ~adaptiveThreshConstant); defaults: OpenCV\'s, except %s'
                           % ', '.join('%s=%s' % kv for kv in sorted(aruco.TYCHO_DETECTOR_PARAMETERS.items())))


def input_topic(crop, crop_file=''):
    """The image topic: the cropper's output when cropping is left to the cropper node."""
    return 'image_cropped' if crop and not crop_file else 'camera/image_rect'


def detector_overrides(has_param, get_param):
    """{field: value} of the detector fields set as private parameters (`~field`)."""
    names = set(aruco.detector_parameter_names()) | set(aruco.VERSION_SPECIFIC_FIELDS)
    return {name: get_param('~' + name) for name in sorted(names) if has_param('~' + name)}


DEFAULTS = {param.name: param.default for param in TRACKER_PARAMS}
REDETECT_MOVE = 1.2     # px: a corner the refinement moved further was found by a doubtful quad
REDETECT_MARGIN = 12    # px around such a marker searched again (the region search's box margin)


def window_split(parameters):
    """(overrides for a detector of the first thresholding window of the DetectorParameters
    `parameters`, overrides for one of its other windows, or None when it has only one)."""
    first, last, step = (parameters.adaptiveThreshWinSizeMin, parameters.adaptiveThreshWinSizeMax,
                         max(1, parameters.adaptiveThreshWinSizeStep))
    alone = {'adaptiveThreshWinSizeMin': first, 'adaptiveThreshWinSizeMax': first}
    return alone, ({'adaptiveThreshWinSizeMin': first + step, 'adaptiveThreshWinSizeMax': last}
                   if last >= first + step else None)


class MarkerTracker(object):
    """Markers of one camera's grey images: detection (in the whole image, or with `search` 'regions'
    around the tags' predicted positions and one band of the image per frame: tycho_tracker.regions),
    then (with `edge_refinement`) corners from the edges, and (with `fit_centres`) each marker shifted
    onto its printed pattern (tycho_tracker.patterns)."""

    def __init__(self, dictionary=DEFAULTS['dictionary'], detector_overrides=None,
                 edge_refinement=DEFAULTS['edge_refinement'], search=DEFAULTS['search'],
                 search_bands=DEFAULTS['search_bands'], verify_missed=DEFAULTS['verify_missed'],
                 fit_centres=DEFAULTS['fit_centres']):
        self.detector = aruco.MarkerDetector(dictionary, detector_overrides)
        self.edge_refinement = edge_refinement
        self.regions = RegionSearch(search_bands) if search == 'regions' else None
        self.verify_missed = verify_missed and edge_refinement and self.regions is not None
        self.fit_centres = fit_centres and edge_refinement
        self.patterns = MarkerPatterns(dictionary) if self.verify_missed or self.fit_centres else None
        if self.regions is not None:
            # The first thresholding window alone finds a tag seen in the last frame (the boxes where
            # it did not are searched again with the full detector) and, in alternate cycles with
            # the other windows, the tags that come into a band.
            def with_windows(windows):
                return aruco.MarkerDetector(dictionary, dict(detector_overrides or {}, **windows)).detect

            first, others = window_split(self.detector.parameters)
            self.quick = with_windows(first)
            self.band_detectors = {ALL: self.detector.detect, FIRST: self.quick,
                                   OTHERS: self.detector.detect if others is None else with_windows(others)}

    @classmethod
    def from_config(cls, config):
        """A tracker set up like the node with private parameters `config` ({name: value}, e.g. the
        launch files' tracker_detector.yaml)."""
        config = dict(config)
        params = read_params(TRACKER_PARAMS, lambda name, default: config.pop(name, default))
        return cls.from_params(params, config)

    @classmethod
    def from_params(cls, params, detector_overrides):
        """A tracker of the values `params` of TRACKER_PARAMS and the detector fields `detector_overrides`."""
        return cls(params['dictionary'], detector_overrides, params['edge_refinement'], params['search'],
                   params['search_bands'], params['verify_missed'], params['fit_centres'])

    def markers(self, image, t=0.0):
        """(ids (n,), corners (n, 4, 2) in pixels) of the markers in the image taken at `t` (s): a grey
        array, or a tycho_common.images.GreyFrame (converted to grey only where it is searched)."""
        frame = image if isinstance(image, GreyFrame) else GreyFrame(image)
        height, width = frame.shape
        if self.regions is None:
            ids, corners = self.detector.detect(frame.convert([(0, 0, width, height)]))
        else:
            band, windows, boxes = self.regions.boxes(t, width, height)
            grey = frame.convert([band] + [box for _, box in boxes])
            ids, corners = detect_in_regions(self.detector.detect, grey, band, boxes, self.quick,
                                             self.band_detectors[windows])
        if self.edge_refinement:
            refined = corners_from_edges(frame.convert(read_boxes(corners)), corners)
            if self.regions is not None:
                refined = self._detected_again(frame, ids, corners, refined)
            ids, corners = self._missed_found(frame, t, ids, refined)
            if self.fit_centres and len(ids):
                corners = self.patterns.centres_fitted(frame.convert(read_boxes(corners)), corners, ids)
        if self.regions is not None:
            self.regions.update(t, ids, corners)
        return ids, corners

    def _missed_found(self, frame, t, ids, corners):
        """`ids`, `corners` with the tags detection missed that are where they should be (verify_missed)."""
        if not self.verify_missed:
            return ids, corners
        missed, predicted = self.regions.predicted(t, ids)
        if not len(missed):
            return ids, corners
        quads = corners_from_edges(frame.convert(read_boxes(predicted)), predicted)
        found = self.patterns.matches(frame.convert(read_boxes(quads)), quads, missed)
        if not found.any():
            return ids, corners
        return (np.concatenate([ids, missed[found]]),
                np.concatenate([np.asarray(corners, np.float64).reshape(-1, 4, 2), quads[found]]))

    def _detected_again(self, frame, ids, found, refined):
        """`refined` (n, 4, 2) with each marker whose corners the edge refinement moved further than
        REDETECT_MOVE from where the region search `found` them detected again in its box by the full
        detector, and refined: the first thresholding window alone (the quick detector of the tags'
        boxes) returns, for some small blurred markers, a quad a few pixels off that the refinement
        cannot pull back whole, where the full detector's windows find the marker to a third of a
        pixel."""
        moved = np.hypot(*(refined - np.asarray(found, np.float64).reshape(-1, 4, 2)).transpose(2, 0, 1)).max(axis=1)
        height, width = frame.shape
        for k in np.flatnonzero(moved > REDETECT_MOVE):
            low = np.floor(refined[k].min(axis=0)) - REDETECT_MARGIN
            high = np.ceil(refined[k].max(axis=0)) + REDETECT_MARGIN + 1
            box = tuple(int(v) for v in np.clip(np.concatenate([low, high]), 0, [width, height, width, height]))
            again_ids, again = detect_in_box(self.detector.detect, frame.convert([box]), box)
            match = np.flatnonzero(np.asarray(again_ids) == ids[k])
            if len(match):
                quad = np.asarray(again[match[0]], np.float64)[None]
                refined[k] = corners_from_edges(frame.convert(read_boxes(quad)), quad)[0]
        return refined

    def messages(self, image, secs, nsecs, frame_id=''):
        """(positions_stamped, marker_corners) messages of the image (as markers()) stamped (secs, nsecs)."""
        ids, corners = self.markers(image, secs + nsecs * 1e-9)
        height, width = image.shape[:2]
        return (positions_message(secs, nsecs, ids, corners),
                corners_message(secs, nsecs, frame_id, width, height, ids, corners))
