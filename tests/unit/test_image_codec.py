"""Images as the trackers receive them (tycho_common.image_message): the fields against genpy's own
serialisation, malformed messages; the grey conversion of tycho_common.images against cv_bridge's; and the
malloc setting of tycho_common.memory."""
import io
import subprocess
import sys

import cv2
import numpy as np
import pytest
from cv_bridge import CvBridge
from sensor_msgs.msg import Image

from tycho_common.checks import StampCheck
from tycho_common.image_message import ImageView
from tycho_common.images import GreyFrame, grey_frame_of, input_problem


def serialised(msg):
    stream = io.BytesIO()
    msg.serialize(stream)
    return bytearray(stream.getvalue())


def image(encoding, height, width, channels, pad=0, seed=0):
    rng = np.random.default_rng(seed)
    step = width * channels + pad
    msg = Image(height=height, width=width, encoding=encoding, step=step,
                data=rng.integers(0, 256, height * step, dtype=np.uint8).tobytes())
    msg.header.seq, msg.header.frame_id = 41, 'camera_0 é'
    msg.header.stamp.secs, msg.header.stamp.nsecs = 1797000000, 2 ** 32 - 1   # as sent, not normalised
    return msg


def test_image_view_holds_the_messages_fields_and_a_view_of_its_bytes():
    msg = image('bgr8', 7, 5, 3, pad=4)
    received = bytearray(serialised(msg))
    view = ImageView().deserialize(received)
    assert view.problem is None and view.header.seq == 41 and view.header.frame_id == 'camera_0 é'
    assert (view.header.stamp.secs, view.header.stamp.nsecs) == (1797000000, 2 ** 32 - 1)
    assert (view.height, view.width, view.encoding, view.is_bigendian, view.step) == (7, 5, 'bgr8', 0, 19)
    assert bytes(view.data) == msg.data
    received[-1] ^= 0xFF                                       # no copy: the view sees the received bytes
    assert view.data[-1] == received[-1]
    assert view.header.stamp.to_sec() == pytest.approx(1797000000 + 4.294967295)
    assert (ImageView._type, ImageView._md5sum, ImageView._full_text) == (Image._type, Image._md5sum, Image._full_text)


def test_malformed_messages_arrive_with_the_reason_and_no_pixels():
    good = serialised(image('mono8', 4, 4, 1))
    huge_string = bytearray(good)
    huge_string[12:16] = (2 ** 31).to_bytes(4, 'little')     # frame_id claims 2 GB
    for broken, reason in ((good[:10], 'shorter'), (good[:-1], 'data length'), (good + b'x', 'data length'),
                           (huge_string, 'string field')):
        view = ImageView().deserialize(broken)
        assert reason in view.problem and len(view.data) == 0
        problem = input_problem(view, StampCheck(0.1, 5.0), 1797000000.0, 'tracker')
        assert problem.kind == 'image data' and problem.text.startswith('tracker: skipped a malformed image: ')


def whole_grey(msg):
    frame = grey_frame_of(ImageView().deserialize(serialised(msg)))
    return frame.convert([(0, 0, frame.shape[1], frame.shape[0])])


@pytest.mark.parametrize('encoding, channels', [('mono8', 1), ('8UC1', 1), ('bgr8', 3), ('rgb8', 3), ('bgra8', 4),
                                                ('rgba8', 4)])
def test_grey_frame_matches_cv_bridge_and_keeps_the_row_step(encoding, channels):
    msg = image(encoding, 31, 17, channels, seed=channels)
    grey = whole_grey(msg)
    as_bridge_reads = msg if encoding != '8UC1' else Image(height=31, width=17, encoding='mono8', step=17, data=msg.data)
    assert grey.shape == (31, 17) and np.array_equal(grey, CvBridge().imgmsg_to_cv2(as_bridge_reads, 'mono8'))
    # Rows padded to a longer step (cv_bridge reads these wrongly): the same pixels as unpadded rows.
    padded = image(encoding, 31, 17, channels, pad=5, seed=channels)
    rows = np.frombuffer(padded.data, np.uint8).reshape(31, -1)[:, :17 * channels]
    unpadded = Image(height=31, width=17, encoding=as_bridge_reads.encoding, step=17 * channels, data=rows.tobytes())
    assert np.array_equal(whole_grey(padded), CvBridge().imgmsg_to_cv2(unpadded, 'mono8'))


@pytest.mark.parametrize('channels', [1, 3])
def test_grey_frame_converts_and_masks_the_boxes_it_is_given(channels):
    rng = np.random.default_rng(4)
    pixels = rng.integers(0, 256, (40, 50, channels) if channels > 1 else (40, 50), dtype=np.uint8)
    truth = cv2.cvtColor(pixels, cv2.COLOR_BGR2GRAY) if channels > 1 else pixels
    mask = np.zeros((40, 50), np.uint8)
    mask[:, 20:] = 255
    frame = GreyFrame(pixels, cv2.COLOR_BGR2GRAY if channels > 1 else None).masked(mask)
    frame.grey[:] = 7                                            # what the buffer held before
    grey = frame.convert([(5, 5, 30, 12), (-3, 30, 60, 99)])     # the second box clipped to the image
    assert np.array_equal(grey[5:12, 20:30], truth[5:12, 20:30]) and not grey[5:12, 5:20].any()
    assert np.array_equal(grey[30:, 20:], truth[30:, 20:]) and not grey[30:, :20].any()
    assert (grey[12:30] == 7).all()                              # nothing asked there: not converted
    frame.grey[6, 25] = 1
    frame.convert([(24, 6, 26, 8)])                              # inside a converted box: left as it is
    assert frame.grey[6, 25] == 1
    plain = GreyFrame(truth)                                     # grey and no mask: the frame itself
    assert plain.convert([(0, 0, 5, 5)]) is truth


def test_encodings_left_to_cv_bridge():
    assert all(grey_frame_of(image(encoding, 4, 4, channels)) is None
               for encoding, channels in (('bayer_rggb8', 1), ('mono16', 2), ('8UC3', 3)))


FAULTS = '''
import resource, sys, threading
import numpy as np
if sys.argv[1] == 'kept':
    from tycho_common.memory import keep_freed_memory
    assert keep_freed_memory()
def work():   # as the tracker's worker thread: a grey frame and a few working images per frame
    start = resource.getrusage(resource.RUSAGE_THREAD).ru_minflt
    for _ in range(50):
        images = [np.ones((1220, 1620), np.uint8) for _ in range(4)]
        del images
    print(resource.getrusage(resource.RUSAGE_THREAD).ru_minflt - start)
worker = threading.Thread(target=work)
worker.start()
worker.join()
'''


def test_freed_frames_are_reused_instead_of_faulted_in_again():
    faults = {mode: int(subprocess.check_output([sys.executable, '-c', FAULTS, mode])) for mode in ('default', 'kept')}
    print('page faults for 50 frames in a worker thread: %(default)d by default, %(kept)d with keep_freed_memory'
          % faults)
    assert faults['default'] > 50 * 400 and faults['kept'] < faults['default'] / 10


def test_the_simulators_images_serialise_as_genpys():
    import genpy
    from tycho_sim.messages import SerializedImage, image_parts
    frame = np.random.default_rng(3).integers(0, 256, (7, 5, 3), dtype=np.uint8)
    stamp = genpy.Time(1797000000, 123456789)
    msg = Image(height=7, width=5, encoding='bgr8', step=15, data=frame.tobytes())
    msg.header.seq, msg.header.stamp, msg.header.frame_id = 12, stamp, 'camera_2'
    prebuilt = SerializedImage(image_parts(frame, stamp, 'camera_2', 'bgr8'))
    prebuilt.header.seq = 12                                     # as rospy sets it before serialising
    stream = io.BytesIO()
    prebuilt.serialize(stream)
    assert stream.getvalue() == bytes(serialised(msg))
    mosaic = frame[..., 0].copy()
    raw = Image(height=7, width=5, encoding='bayer_rggb8', step=5, data=mosaic.tobytes())
    raw.header.seq, raw.header.stamp, raw.header.frame_id = 12, stamp, 'camera_2'
    prebuilt = SerializedImage(image_parts(mosaic, stamp, 'camera_2', 'bayer_rggb8'))
    prebuilt.header.seq = 12
    stream = io.BytesIO()
    prebuilt.serialize(stream)
    assert stream.getvalue() == bytes(serialised(raw))
    assert (SerializedImage._type, SerializedImage._md5sum, SerializedImage._has_header) == (Image._type, Image._md5sum, True)
