"""The positions layout: round trip, rounding and clamping, malformed lengths; the sub-pixel variant and
its self-describing layout."""
import numpy as np
import pytest
from std_msgs.msg import MultiArrayDimension

from tycho_tracker.positions import (CORNER_LABEL, SUBPIXELS, MalformedPositions, decode_positions,
                                     encode_positions, frame_of_message, positions_message)


def test_round_trip():
    corners = np.array([[[10.2, 20.7], [30.5, 20.4], [30.1, 40.9], [10.0, 40.0]],
                        [[100.0, 5.0], [120.0, 5.0], [120.0, 25.0], [100.0, 25.0]]])
    data = encode_positions(17, 250000000, [7, 49], corners)
    assert data[:2] == [17, 250000000] and len(data) == 2 + 2 * 9
    assert data[2:11] == [7, 10, 21, 30, 20, 30, 41, 10, 40]   # rounded to nearest (30.5 → 30: to even)
    frame = decode_positions(data)
    assert (frame.secs, frame.nsecs) == (17, 250000000)
    assert frame.ids.tolist() == [7, 49]
    assert np.array_equal(frame.corners, np.rint(corners))


def test_no_detection_is_just_the_stamp():
    data = encode_positions(3, 4, [], np.zeros((0, 4, 2)))
    assert data == [3, 4]
    frame = decode_positions(data)
    assert frame.ids.shape == (0,) and frame.corners.shape == (0, 4, 2)


def test_negative_corners_are_clamped_at_zero():
    data = encode_positions(1, 0, [3], [[[-0.7, 2.0], [10.0, -3.0], [10.0, 10.0], [0.2, 10.0]]])
    assert data[3:] == [0, 2, 10, 0, 10, 10, 0, 10]


@pytest.mark.parametrize('length', [0, 1, 3, 10, 12, 19])
def test_malformed_lengths_are_refused(length):
    with pytest.raises(MalformedPositions, match='%d entries' % length):
        decode_positions(list(range(length)))


def test_subpixel_message_round_trip_and_describes_its_unit():
    corners = np.array([[[10.2, 20.7], [30.5, 20.4], [30.1, 40.9], [10.0, 40.0]]])
    message = positions_message(5, 6, [7], corners, SUBPIXELS)
    assert message.data[3] == round(10.2 * SUBPIXELS)
    assert message.layout.data_offset == 2
    assert [d.label for d in message.layout.dim] == ['markers', CORNER_LABEL % SUBPIXELS]
    assert message.layout.dim[0].size == 1
    frame = frame_of_message(message)
    assert frame.ids.tolist() == [7]
    assert np.abs(frame.corners - corners).max() <= 0.5 / SUBPIXELS


def test_whole_pixel_message_is_the_original():
    message = positions_message(5, 6, [7], np.full((1, 4, 2), 3.4))
    assert not message.layout.dim and message.layout.data_offset == 0
    assert list(message.data) == [5, 6, 7] + [3] * 8
    assert frame_of_message(message).corners.max() == 3.0


def test_foreign_or_inconsistent_layouts_are_refused():
    message = positions_message(5, 6, [7, 8], np.ones((2, 4, 2)), 16)
    message.layout.dim[0].size = 3
    with pytest.raises(MalformedPositions, match='announces 3 markers, data holds 2'):
        frame_of_message(message)
    message.layout.dim = [MultiArrayDimension(label='pixels', size=9, stride=9)]
    with pytest.raises(MalformedPositions, match="not Tycho's"):
        frame_of_message(message)
