"""A camera's images written to a lossless video file, which image_publisher (camera:=video) plays back
into the same chain: lossless (FFV1 in Matroska), so a video of a simulated run tracks like the run.

The file appears under its name only once it is complete (written beside it as a hidden partial file,
then renamed): a reader never sees half a video.
"""
import os

import cv2

CODEC = 'FFV1'


class VideoFileError(RuntimeError):
    pass


def partial_path(path):
    """Where `path` is written until it is complete: hidden, same directory and extension (the
    extension chooses the container)."""
    directory, name = os.path.split(os.path.abspath(path))
    stem, extension = os.path.splitext(name)
    return os.path.join(directory, '.%s.partial%s' % (stem, extension))


class VideoFile(object):
    """Frames (BGR, all of one size) appended to a lossless video at `path`, `fps` frames a second."""

    def __init__(self, path, fps):
        if not path.endswith('.mkv'):
            raise VideoFileError('video file %s: the name must end in .mkv (Matroska holds FFV1)' % path)
        directory = os.path.dirname(os.path.abspath(path))
        if not os.path.isdir(directory):
            raise VideoFileError('video file %s: directory %s does not exist' % (path, directory))
        self.path, self.fps = path, float(fps)
        self.size = None
        self.frames = 0
        self.closed = False
        self._writer = None

    def write(self, bgr):
        """Appends one frame; a frame of another size than the first is refused (ValueError)."""
        if self.closed:
            raise VideoFileError('video file %s is closed' % self.path)
        height, width = bgr.shape[:2]
        if self._writer is None:
            self.size = (width, height)
            self._writer = cv2.VideoWriter(partial_path(self.path), cv2.VideoWriter_fourcc(*CODEC), self.fps,
                                           self.size)
            if not self._writer.isOpened():
                raise VideoFileError('video file %s: OpenCV cannot write %s video here' % (self.path, CODEC))
        elif (width, height) != self.size:
            raise ValueError('frame of %d × %d px in a video of %d × %d' % ((width, height) + self.size))
        self._writer.write(bgr)
        self.frames += 1

    def close(self):
        """Completes the file (renamed into place); returns the frames written. Without frames no file
        is made."""
        self.closed = True
        if self._writer is not None:
            self._writer.release()
            self._writer = None
            os.replace(partial_path(self.path), self.path)
        return self.frames
