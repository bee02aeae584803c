"""The click calibration of one camera's region of interest, without the window: vertices in
full-resolution pixels from clicks on the image shown scaled by `ratio`, undo, closing and what to tell
the user; where each camera's window goes on the screen; and where its crop file is by default."""
import os

from tycho_common.crop import polygon_problem


def crop_file(namespace, directory=None):
    """Path of the crop file of the camera in `namespace` (e.g. /camera_0): <directory>/<ns>_cropper.yaml,
    by default in tycho_cropper/config (the original's place)."""
    if directory is None:
        from tycho_common.paths import package_dir
        directory = os.path.join(package_dir('tycho_cropper', __file__), 'config')
    name = namespace.strip('/').replace('/', '_') or 'camera'
    return os.path.join(directory, '%s_cropper.yaml' % name)


def image_from_display(x, y, ratio, width, height):
    """The full-resolution pixel of display point (x, y) of an image shown scaled by `ratio`: rounded
    (the original truncated) and clamped to the width × height image."""
    return (min(max(int(round(x / ratio)), 0), width - 1), min(max(int(round(y / ratio)), 0), height - 1))


def display_from_image(x, y, ratio):
    """Where full-resolution pixel (x, y) is drawn in the display scaled by `ratio`."""
    return x * ratio, y * ratio


HELP = 'left click: add a vertex · Backspace/Ctrl-Z: remove the last · right click/Enter: close · Esc: cancel'


class CropSession(object):
    """Vertices clicked on one camera's live image."""

    def __init__(self, ratio):
        if not ratio > 0:
            raise ValueError('ratio must be > 0 (the display scale), not %r' % ratio)
        self.ratio = ratio
        self.size = None            # (width, height) of the full-resolution image, once one came
        self.vertices = []
        self.message = 'waiting for the first image'

    def set_image_size(self, width, height):
        if self.size != (width, height):
            if self.size is not None and self.vertices:
                self.vertices = []
                self.message = 'the image size changed to %d × %d: vertices cleared' % (width, height)
            elif self.size is None:
                self.message = '0 vertices'
            self.size = (width, height)

    def add(self, x, y):
        """A left click at display point (x, y)."""
        if self.size is None:
            self.message = 'no image yet: wait for the camera before clicking'
            return
        self.vertices.append(image_from_display(x, y, self.ratio, *self.size))
        self.message = '%d vertices; last (%d, %d)' % ((len(self.vertices),) + self.vertices[-1])

    def undo(self):
        if self.vertices:
            self.vertices.pop()
            self.message = '%d vertices (removed the last)' % len(self.vertices)
        else:
            self.message = 'no vertex to remove'

    def close(self):
        """The polygon's vertices if it can be closed; otherwise None, the message saying why."""
        problem = polygon_problem(self.vertices)
        if problem:
            self.message = 'cannot close: %s' % problem
            return None
        self.message = 'closed with %d vertices' % len(self.vertices)
        return list(self.vertices)


def window_position(index, width, height, screen_width, screen_height, gap=8):
    """(x, y) of camera `index`'s window of width × height: side by side, row after row, while they fit
    on the screen; cascaded by 40 px otherwise. So three windows never hide one another where they fit."""
    per_row = max(1, (screen_width + gap) // (width + gap))
    rows = max(1, (screen_height + gap) // (height + gap))
    if index < per_row * rows:
        return (index % per_row) * (width + gap), (index // per_row) * (height + gap)
    return 40 * index, 40 * index
