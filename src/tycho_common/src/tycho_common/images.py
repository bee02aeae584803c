"""Images in: the checks of tycho_common.checks, then the conversion to what a node works on (a colour
array for the cropper and its calibration, a GreyFrame for the tracker). One definition for every
image consumer."""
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


class GreyFrame(object):
    """The grey image of an 8-bit frame, converted (and masked, with a crop mask) only where it is
    read: the tracker's region search reads about a fifth of each frame, and converting a
    1620 × 1220 colour frame whole costs about 1 ms, a tenth of a tracker's budget per frame.

    `grey` is the (height, width) image; a pixel of it is valid once convert() was given a box
    holding it (for a grey frame without a mask, `grey` is the frame itself and always valid)."""

    def __init__(self, pixels, code=None, mask=None):
        self.pixels, self.code, self.mask = pixels, code, mask
        self.shape = pixels.shape[:2]
        if code is None and mask is None:
            self.grey, self._done = pixels, None
        else:
            self.grey, self._done = np.empty(self.shape, np.uint8), np.zeros((0, 4), np.int64)

    def masked(self, mask):
        """This frame with the pixels outside `mask` ((height, width), 0 or 255) black."""
        return GreyFrame(self.pixels, self.code, mask)

    def convert(self, boxes):
        """`grey`, valid in each of `boxes` ((x0, y0, x1, y1), clipped to the image) from now on."""
        if self._done is None:
            return self.grey
        import cv2
        height, width = self.shape
        boxes = np.clip(np.asarray(boxes, np.int64).reshape(-1, 4), 0, [width, height, width, height])
        done = self._done[None]
        inside = ((done[..., 0] <= boxes[:, None, 0]) & (done[..., 1] <= boxes[:, None, 1])
                  & (boxes[:, None, 2] <= done[..., 2]) & (boxes[:, None, 3] <= done[..., 3])).any(axis=1)
        boxes = boxes[~inside]
        for x0, y0, x1, y1 in boxes.tolist():
            if x1 <= x0 or y1 <= y0:
                continue
            target = self.grey[y0:y1, x0:x1]
            if self.code is None:
                cv2.bitwise_and(self.pixels[y0:y1, x0:x1], self.mask[y0:y1, x0:x1], dst=target)
                continue
            cv2.cvtColor(self.pixels[y0:y1, x0:x1], self.code, dst=target)
            if self.mask is not None:
                cv2.bitwise_and(target, self.mask[y0:y1, x0:x1], dst=target)
        self._done = np.concatenate([self._done, boxes])
        return self.grey


def grey_frame_of(msg):
    """The GreyFrame of an 8-bit image message, straight from its bytes (no copy), or None for the
    encodings left to cv_bridge."""
    direct = _GREY_DIRECT.get(msg.encoding)
    if direct is None:
        return None
    import cv2
    channels, code = direct
    return GreyFrame(pixels_of(msg, channels), None if code is None else getattr(cv2, code))


def input_problem(msg, stamps, now, what):
    """Problem of an image message (sensor_msgs/Image or tycho_common.image_message.ImageView) whose
    fields (tycho_common.checks.image_problem) or stamp (a StampCheck, against `now`) are not usable;
    `what` names the receiver in the text."""
    malformed = getattr(msg, 'problem', None)
    if malformed:
        return Problem('image data', '%s: skipped a malformed image: %s' % (what, malformed))
    return (image_problem(msg, what)
            or stamps.problem(msg.header.stamp.secs, msg.header.stamp.nsecs, now, what + ': image'))


def _conversion_problem(msg, encoding, what, error):
    return Problem('image conversion', '%s: skipped an image with encoding %r (%dx%d): cannot convert it to %s '
                   '(%s). Publish bgr8, rgb8, mono8 or bayer_* images.'
                   % (what, msg.encoding, msg.width, msg.height, encoding, error))


def image_array(msg, encoding, bridge, stamps, now, what):
    """(numpy image in `encoding` (e.g. 'bgr8'), None) of the sensor_msgs/Image `msg` (or a
    ImageView), or (None, Problem) when its input_problem or its conversion (cv_bridge `bridge`)
    fails."""
    problem = input_problem(msg, stamps, now, what)
    if problem:
        return None, problem
    try:
        return bridge.imgmsg_to_cv2(msg, encoding), None
    except Exception as error:   # cv_bridge raises several types; none may stop the node
        return None, _conversion_problem(msg, encoding, what, error)


def grey_frame(msg, bridge, what):
    """(GreyFrame, None) of an image message that passed input_problem: 8-bit grey and colour
    encodings read from the message's bytes, the others (bayer_*) converted whole by cv_bridge; or
    (None, Problem)."""
    try:
        frame = grey_frame_of(msg)
        return (frame if frame is not None else GreyFrame(bridge.imgmsg_to_cv2(msg, 'mono8'))), None
    except Exception as error:   # cv_bridge raises several types; none may stop the node
        return None, _conversion_problem(msg, 'mono8', what, error)
