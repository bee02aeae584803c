"""The size of a camera's images, for the checks on its markers' corners: from the node's parameters
until the camera's camera_info says otherwise (the transformer and the calibrator alike)."""
from tycho_common.checks import MAX_IMAGE_SIDE, Problem
from tycho_common.params import Param, positive

IMAGE_SIZE_PARAMS = (
    Param('image_width', 1620, int, 'px, the image width until camera/camera_info gives it', positive),
    Param('image_height', 1220, int, 'px, the image height until camera/camera_info gives it', positive),
)


class ImageSize(object):
    """[width, height] of the images, kept up to date from sensor_msgs/CameraInfo."""

    def __init__(self, params):
        self.size = [params['image_width'], params['image_height']]

    def update(self, msg, what):
        """(whether the size changed, Problem of an unusable camera_info or None)."""
        if [msg.width, msg.height] == self.size:
            return False, None
        if not (0 < msg.width <= MAX_IMAGE_SIDE and 0 < msg.height <= MAX_IMAGE_SIDE):
            return False, Problem('camera_info size', '%s: camera_info of %d x %d px ignored (width and height must '
                                  'be 1 … %d)' % (what, msg.width, msg.height, MAX_IMAGE_SIDE))
        self.size = [msg.width, msg.height]
        return True, None
