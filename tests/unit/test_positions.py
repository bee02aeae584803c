"""The trackers' outputs (tycho_common.positions): positions_stamped's round trip, rounding and
clamping, malformed lengths; marker_corners' round trip and refusals; the markers a transformer may use."""
import numpy as np
import pytest
from std_msgs.msg import MultiArrayDimension

from tycho_common.positions import (MalformedPositions, PositionsFrame, corners_message, decode_positions,
                                    encode_positions, frame_of_message, positions_message, usable_markers)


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


def test_marker_corners_round_trip_with_the_images_header_and_size():
    import io
    from tycho_msgs.msg import MarkerCorners
    corners = np.array([[[10.2, 20.7], [30.5, 20.4], [30.1, 40.9], [10.0, 40.0]],
                        [[100.0, 5.0], [120.0, 5.0], [120.0, 25.0], [100.0, 25.0]]])
    message = corners_message(5, 6, 'camera_2', 1620, 1220, [7, 49], corners)
    stream = io.BytesIO()
    message.serialize(stream)
    received = MarkerCorners().deserialize(stream.getvalue())
    frame, size = frame_of_message(received)
    assert (frame.secs, frame.nsecs, size, received.header.frame_id) == (5, 6, (1620, 1220), 'camera_2')
    assert frame.ids.tolist() == [7, 49] and np.array_equal(frame.corners, corners)
    empty, _ = frame_of_message(corners_message(5, 6, '', 10, 10, [], np.zeros((0, 4, 2))))
    assert empty.ids.shape == (0,) and empty.corners.shape == (0, 4, 2)


def test_malformed_marker_corners_are_refused():
    message = corners_message(5, 6, '', 1620, 1220, [7], np.ones((1, 4, 2)))
    message.corners = message.corners[:-1]
    with pytest.raises(MalformedPositions, match='7 corner values for 1 markers'):
        frame_of_message(message)
    for width, height in ((0, 1220), (1620, 2 ** 32 - 1)):
        bad = corners_message(5, 6, '', width, height, [], np.zeros((0, 4, 2)))
        with pytest.raises(MalformedPositions, match='width and height must be'):
            frame_of_message(bad)


def test_corners_that_are_not_numbers_or_not_a_marker_are_dropped():
    square = [[10.0, 10.0], [30.0, 10.0], [30.0, 30.0], [10.0, 30.0]]
    corners = np.array([square, square, square, square[::-1]], np.float64)
    corners[0, 1, 0], corners[1, 2, 1] = np.nan, np.inf
    frame = PositionsFrame(1, 0, np.array([1, 2, 3, 4]), corners)
    kept, problems = usable_markers(frame, 100, 100)
    assert kept.ids.tolist() == [3]
    # At the image's edge: dropped for poses, kept where any marker inside the image will do.
    edge = PositionsFrame(1, 0, np.array([5]), np.array([[[1.0, 10.0], [21.0, 10.0], [21.0, 30.0], [1.0, 30.0]]]))
    assert usable_markers(edge, 100, 100)[0].ids.tolist() == []
    assert usable_markers(edge, 100, 100, edge_margin=0.0)[0].ids.tolist() == [5]
    assert [p.kind for p in problems] == ['corners not finite', 'corners not finite', 'degenerate marker']


def test_whole_pixel_message_is_the_original():
    message = positions_message(5, 6, [7], np.full((1, 4, 2), 3.4))
    assert not message.layout.dim and message.layout.data_offset == 0
    assert list(message.data) == [5, 6, 7] + [3] * 8
    frame, size = frame_of_message(message)
    assert frame.corners.max() == 3.0 and size is None


def test_positions_with_a_layout_are_refused():
    message = positions_message(5, 6, [7, 8], np.ones((2, 4, 2)))
    message.layout.dim = [MultiArrayDimension(label='markers', size=2, stride=18)]
    with pytest.raises(MalformedPositions, match='sub-pixel corners come on tracker/marker_corners'):
        frame_of_message(message)
