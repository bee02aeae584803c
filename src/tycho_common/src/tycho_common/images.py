"""Images in: the checks of tycho_common.checks, then the conversion to the array a node works on.
One definition for every image consumer (tracker, cropper, cropper calibration)."""
import numpy as np

from tycho_common.checks import Problem, image_problem

#: 8-bit encodings turned grey by OpenCV straight from the message's bytes (no copy for mono8 and
#: 8UC1, one channel: grey is the only reading): encoding → (channels, cv2 conversion code name or None).
#: 8UC3 has no channel order: left to cv_bridge, which refuses it.
_GREY_DIRECT = {'mono8': (1, None), '8UC1': (1, None), 'bgr8': (3, 'COLOR_BGR2GRAY'), 'rgb8': (3, 'COLOR_RGB2GRAY'),
                'bgra8': (4, 'COLOR_BGRA2GRAY'), 'rgba8': (4, 'COLOR_RGBA2GRAY')}


def pixels_of(msg, channels):
    """The (height, width[, channels]) uint8 view of an 8-bit image message's data (row step kept)."""
    shape = (msg.height, msg.width) + ((channels,) if channels > 1 else ())
    strides = (msg.step, channels, 1)[:len(shape)]
    return np.ndarray(shape, np.uint8, msg.data, strides=strides)


def grey_of(msg):
    """The grey image of an 8-bit image message (a view of its data for mono8), or None for the
    encodings left to cv_bridge."""
    direct = _GREY_DIRECT.get(msg.encoding)
    if direct is None:
        return None
    import cv2
    channels, code = direct
    pixels = pixels_of(msg, channels)
    return pixels if code is None else cv2.cvtColor(pixels, getattr(cv2, code))


def image_array(msg, encoding, bridge, stamps, now, what):
    """(numpy image in `encoding` ('bgr8' or 'mono8'), None) of the sensor_msgs/Image `msg` (or a
    tycho_common.image_wire.WireImage), or (None, Problem) when its fields, its stamp (a StampCheck,
    against `now`) or its conversion (cv_bridge `bridge`) fail. `what` names the receiver in the
    problem's text. A mono8 result may be a read-only view of the message's data."""
    problem = image_problem(msg, what) or stamps.problem(msg.header.stamp.secs, msg.header.stamp.nsecs, now,
                                                         what + ': image')
    if problem:
        return None, problem
    try:
        grey = grey_of(msg) if encoding == 'mono8' else None
        return (grey if grey is not None else bridge.imgmsg_to_cv2(msg, encoding)), None
    except Exception as error:   # cv_bridge raises several types; none may stop the node
        return None, Problem('image conversion', '%s: skipped an image with encoding %r (%dx%d): cannot convert '
                             'it to %s (%s). Publish bgr8, rgb8, mono8 or bayer_* images.'
                             % (what, msg.encoding, msg.width, msg.height, encoding, error))
