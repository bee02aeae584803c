"""What the tracker node does with one image, and its parameters."""
from tycho_common.params import Param
from tycho_tracker import aruco
from tycho_tracker.positions import encode_positions


def _dictionary(name):
    try:
        aruco.get_dictionary(name)
    except ValueError as error:
        return str(error)
    return None


TRACKER_PARAMS = (
    Param('crop', False, bool, 'true: track image_cropped (the cropper\'s output); false: '
          'camera/image_rect_color'),
    Param('dictionary', aruco.DEFAULT_DICTIONARY, str, 'OpenCV predefined ArUco dictionary', _dictionary),
)

DETECTOR_PARAMETERS_DOC = ('any field of OpenCV\'s aruco DetectorParameters, as a private parameter of '
                           'the same name (e.g. ~adaptiveThreshConstant); defaults: OpenCV\'s, except %s'
                           % ', '.join('%s=%s' % kv for kv in sorted(aruco.TYCHO_DETECTOR_PARAMETERS.items())))


def input_topic(crop):
    return 'image_cropped' if crop else 'camera/image_rect_color'


def detector_overrides(has_param, get_param):
    """{field: value} of the detector fields set as private parameters (`~field`)."""
    names = set(aruco.detector_parameter_names()) | set(aruco.VERSION_SPECIFIC_FIELDS)
    return {name: get_param('~' + name) for name in sorted(names) if has_param('~' + name)}


def positions_of_image(detector, image, secs, nsecs):
    """The positions_stamped data of `image` stamped (secs, nsecs)."""
    ids, corners = detector.detect(image)
    return encode_positions(secs, nsecs, ids, corners)
