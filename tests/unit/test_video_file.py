"""tycho_recorder.video: lossless, complete only once closed, one frame size."""
import os

import cv2
import numpy as np
import pytest

from tycho_recorder.video import VideoFile, VideoFileError, partial_path


def frames(count, size=(64, 48)):
    rng = np.random.RandomState(7)
    return [rng.randint(0, 256, (size[1], size[0], 3), np.uint8) for _ in range(count)]


def test_frames_read_back_bit_for_bit_and_the_file_appears_only_when_closed(tmp_path):
    path = str(tmp_path / 'camera_2.mkv')
    video = VideoFile(path, 15)
    written = frames(5)
    for frame in written:
        video.write(frame)
    assert not os.path.exists(path) and os.path.exists(partial_path(path))
    assert video.close() == 5
    assert os.path.exists(path) and not os.path.exists(partial_path(path))
    capture = cv2.VideoCapture(path)
    for frame in written:
        ok, read = capture.read()
        assert ok and np.array_equal(read, frame)
    assert not capture.read()[0]


def test_refusals(tmp_path):
    with pytest.raises(VideoFileError, match='.mkv'):
        VideoFile(str(tmp_path / 'x.avi'), 15)
    with pytest.raises(VideoFileError, match='does not exist'):
        VideoFile(str(tmp_path / 'nowhere' / 'x.mkv'), 15)
    video = VideoFile(str(tmp_path / 'x.mkv'), 15)
    video.write(frames(1)[0])
    with pytest.raises(ValueError, match='64 × 48'):
        video.write(frames(1, (32, 48))[0])
    video.close()
    with pytest.raises(VideoFileError, match='closed'):
        video.write(frames(1)[0])


def test_no_frames_no_file(tmp_path):
    video = VideoFile(str(tmp_path / 'x.mkv'), 15)
    assert video.close() == 0
    assert os.listdir(str(tmp_path)) == []
