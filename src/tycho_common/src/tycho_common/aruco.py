"""The one adapter over OpenCV's two ArUco APIs.

OpenCV up to 4.6 (Ubuntu 20.04's 4.2, Debian 12's 4.6) has the legacy functions
(`detectMarkers`, `DetectorParameters_create`, `drawMarker`); 4.7 and later have `ArucoDetector`,
`DetectorParameters()` and `generateImageMarker`. Everything else in Tycho goes through this module.
"""
import cv2
import numpy as np

DEFAULT_DICTIONARY = 'DICT_4X4_50'

#: The original Tycho's five changes to OpenCV's detector defaults; all other fields stay
#: at OpenCV's defaults.
TYCHO_DETECTOR_PARAMETERS = {
    'adaptiveThreshWinSizeMax': 9,
    'adaptiveThreshWinSizeStep': 2,
    'minDistanceToBorder': 0,
    'perspectiveRemovePixelPerCell': 5,
    'cornerRefinementMethod': 'CORNER_REFINE_SUBPIX',
}

#: Fields that only some OpenCV versions have: set where they exist, ignored (and reported) elsewhere,
#: so that one configuration serves OpenCV 4.2 to 4.11.
VERSION_SPECIFIC_FIELDS = ('relativeCornerRefinmentWinSize', 'useAruco3Detection',
                           'minSideLengthCanonicalImg', 'minMarkerLengthRatioOriginalImg',
                           'minGroupDistance', 'detectInvertedMarker', 'aprilTagQuadDecimate',
                           'aprilTagQuadSigma', 'aprilTagMinClusterPixels', 'aprilTagMaxNmaxima',
                           'aprilTagCriticalRad', 'aprilTagMaxLineFitMse', 'aprilTagMinWhiteBlackDiff',
                           'aprilTagDeglitch')

_NEW_API = hasattr(cv2.aruco, 'ArucoDetector')


def get_dictionary(name):
    """The predefined dictionary called `name` (e.g. 'DICT_4X4_50')."""
    code = getattr(cv2.aruco, name, None) if name.startswith('DICT_') else None
    if not isinstance(code, int):
        raise ValueError('unknown ArUco dictionary %r (expected a name such as DICT_4X4_50)' % name)
    return cv2.aruco.getPredefinedDictionary(code)


def dictionary_size(dictionary):
    """Number of markers in `dictionary` (valid IDs are 0 … size − 1)."""
    return int(dictionary.bytesList.shape[0])


def marker_image(dictionary, marker_id, side_px, border_bits=1):
    """The marker's bitmap (uint8, 0 black / 255 white), `side_px` square, without a white margin."""
    if _NEW_API:
        return cv2.aruco.generateImageMarker(dictionary, marker_id, side_px, borderBits=border_bits)
    image = np.zeros((side_px, side_px), np.uint8)
    return cv2.aruco.drawMarker(dictionary, marker_id, side_px, image, border_bits)


def _new_parameters():
    return cv2.aruco.DetectorParameters() if _NEW_API else cv2.aruco.DetectorParameters_create()


def detector_parameter_names():
    """Names of every settable field of OpenCV's DetectorParameters here."""
    params = _new_parameters()
    return sorted(n for n in dir(params) if not n.startswith('_') and not callable(getattr(params, n)))


def make_detector_parameters(overrides=None, ignored=None):
    """OpenCV DetectorParameters: Tycho's defaults, then `overrides` (name → value).

    `cornerRefinementMethod` may be given as a name ('CORNER_REFINE_SUBPIX') or as OpenCV's number.
    A VERSION_SPECIFIC_FIELDS entry this OpenCV lacks is skipped and its name appended to `ignored`
    (a list), if given. Raises ValueError naming the field for an unknown field or a value of the
    wrong type.
    """
    values = dict(TYCHO_DETECTOR_PARAMETERS)
    values.update(overrides or {})
    params = _new_parameters()
    for name, value in values.items():
        if name.startswith('_') or not hasattr(params, name) or callable(getattr(params, name)):
            if name in VERSION_SPECIFIC_FIELDS:
                if ignored is not None:
                    ignored.append(name)
                continue
            raise ValueError('unknown ArUco detector parameter %r (OpenCV %s)' % (name, cv2.__version__))
        if name == 'cornerRefinementMethod' and isinstance(value, str):
            code = getattr(cv2.aruco, value, None)
            if not value.startswith('CORNER_REFINE_') or not isinstance(code, int):
                raise ValueError('cornerRefinementMethod %r is not one of CORNER_REFINE_NONE, '
                                 '_SUBPIX, _CONTOUR, _APRILTAG' % value)
            value = code
        current = getattr(params, name)
        try:
            if isinstance(current, bool):
                if not isinstance(value, bool):
                    raise TypeError
            elif isinstance(current, int):
                if isinstance(value, bool) or int(value) != value:
                    raise TypeError
                value = int(value)
            elif isinstance(current, float):
                if isinstance(value, bool):
                    raise TypeError
                value = float(value)
            setattr(params, name, value)
        except (TypeError, ValueError):
            raise ValueError('ArUco detector parameter %s=%r: expected a %s'
                             % (name, value, type(current).__name__))
    return params


class MarkerDetector(object):
    """Detects markers of one dictionary with one set of detector parameters."""

    def __init__(self, dictionary_name=DEFAULT_DICTIONARY, parameter_overrides=None):
        self.dictionary = get_dictionary(dictionary_name)
        self.size = dictionary_size(self.dictionary)
        self.ignored_parameters = []
        self.parameters = make_detector_parameters(parameter_overrides, self.ignored_parameters)
        self._perimeter_rates = (self.parameters.minMarkerPerimeterRate, self.parameters.maxMarkerPerimeterRate)
        self._scale = 1.0
        if _NEW_API:
            self._detector = cv2.aruco.ArucoDetector(self.dictionary, self.parameters)

    def _scale_perimeters(self, scale):
        """OpenCV's perimeter limits are rates of the image's longer side: scaled so that a part of a
        frame is searched with the frame's limits in pixels."""
        if scale == self._scale:
            return
        self._scale = scale
        self.parameters.minMarkerPerimeterRate = self._perimeter_rates[0] * scale
        self.parameters.maxMarkerPerimeterRate = self._perimeter_rates[1] * scale
        if _NEW_API:
            self._detector.setDetectorParameters(self.parameters)

    def detect(self, image, frame_side=None):
        """(ids, corners) of the markers in `image` (grey or BGR).

        ids: int array (n,); corners: float32 array (n, 4, 2), OpenCV's corner order (TL, TR, BR, BL
        of the printed marker), pixel coordinates with pixel centres at integers. `frame_side`: the
        longer side (px) of the frame `image` was cut from, whose marker size limits apply (a small
        box searched with limits relative to its own size would take every speck of noise for a
        candidate: several times the cost, and quads no frame search would consider).
        """
        self._scale_perimeters(1.0 if frame_side is None else float(frame_side) / max(image.shape[:2]))
        if _NEW_API:
            corners, ids, _ = self._detector.detectMarkers(image)
        else:
            corners, ids, _ = cv2.aruco.detectMarkers(image, self.dictionary, parameters=self.parameters)
        if ids is None or len(ids) == 0:
            return np.zeros((0,), np.int64), np.zeros((0, 4, 2), np.float32)
        return ids.reshape(-1).astype(np.int64), np.asarray(corners, np.float32).reshape(-1, 4, 2)
