"""The ArUco analysis on synthetic bags written with the rosbag API, with known message counts: exact
rates, the in-view rate, the ranking with ties, missing topics, zero frames, real directories, and the
same CSV bytes on a second run."""
import io
import os

import numpy as np
import pytest
import rosbag
import rospy
from geometry_msgs.msg import Point32, PolygonStamped
from nav_msgs.msg import Odometry
from std_msgs.msg import UInt32MultiArray

from tycho_aruco.analysis import analyse, parse_arguments
from tycho_aruco.bags import bag_files, read_bag
from tycho_aruco.rates import camera_rates, mean_over_cameras, ranking, rate_in_view_of, rate_of

T0 = 1000


def frame(stamp):
    return UInt32MultiArray(data=[stamp.secs, stamp.nsecs])


def odom(stamp, x=0.0, y=0.0):
    msg = Odometry()
    msg.header.stamp = stamp
    msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
    return msg


def view(xmin, xmax):
    msg = PolygonStamped()
    msg.header.frame_id = 'odom'
    msg.polygon.points = [Point32(x, y, 0) for x, y in ((xmin, -1), (xmax, -1), (xmax, 1), (xmin, 1))]
    return msg


def write_bag(path, cameras, frames=10, views=True):
    """cameras: {index: {tag: [(frame k, x)]}}: frames k = 0 … frames-1 at 15 Hz on every camera;
    camera 0 sees x < 0.5, camera 1 x > -0.5 (views)."""
    with rosbag.Bag(path, 'w') as bag:
        for index, detections in cameras.items():
            if views:
                bag.write('/camera_%d/view' % index, view(-2.0, 0.5) if index == 0 else view(-0.5, 2.0),
                          rospy.Time(T0))
            for k in range(frames):
                stamp = rospy.Time(T0) + rospy.Duration(k / 15.0)
                bag.write('/camera_%d/tracker/positions_stamped' % index, frame(stamp), stamp)
                for tag, seen in detections.items():
                    for when, x in seen:
                        if when == k:
                            bag.write('/camera_%d/epuck_%d/odom' % (index, tag), odom(stamp, x), stamp)


def test_exact_rates_and_the_rate_in_view(tmp_path):
    path = str(tmp_path / 'a.bag')
    write_bag(path, {
        0: {3: [(k, 0.0) for k in range(10)], 7: [(k, -1.0) for k in (0, 2, 4, 6, 8)], 12: [(k, 1.0) for k in range(3)]},
        1: {3: [(k, 0.0) for k in range(0, 10, 2)], 12: [(k, 1.0) for k in range(10)]},
    })
    contents = read_bag(path)
    assert sorted(contents.cameras) == ['camera_0', 'camera_1'] and len(contents.cameras['camera_0'].frames) == 10
    assert contents.duration == pytest.approx(9 / 15.0)
    tags = [3, 7, 12, 40]
    zero = camera_rates(contents.cameras, 'camera_0', tags)
    one = camera_rates(contents.cameras, 'camera_1', tags)
    assert rate_of(zero).tolist() == [1.0, 0.5, 0.3, 0.0]
    assert rate_of(one).tolist() == [0.5, 0.0, 1.0, 0.0]
    # Camera 0 sees x < 0.5 (less the tag's half diagonal): tag 12 at x = 1 was out of its view for
    # frames 3 … 9 (camera 1 placed it there), so it was seen in all 3 frames it could be.
    assert zero.frames_in_view.tolist() == [10, 10, 3, 0] and rate_in_view_of(zero)[:3].tolist() == [1.0, 0.5, 1.0]
    # Camera 1 (x > -0.5): tag 7 at x = -1 never in view; tag 3 at 0, in view every frame, seen in half.
    assert one.frames_in_view.tolist() == [10, 0, 10, 0]
    assert rate_in_view_of(one)[0] == 0.5 and np.isnan(rate_in_view_of(one)[1])
    assert mean_over_cameras([rate_of(zero), rate_of(one)]).tolist() == pytest.approx([0.75, 0.25, 0.65, 0.0])


def test_ranking_by_descending_median_ties_lower_id_first():
    matrix = np.array([[0.5, 0.9, 0.5, 0.1, np.nan],
                       [0.7, 0.9, 0.7, 0.3, np.nan],
                       [0.6, 0.1, 0.6, 0.2, np.nan]])
    assert ranking(matrix, [10, 11, 12, 13, 14]) == [11, 10, 12, 13, 14]
    assert ranking(matrix, [12, 11, 10, 13, 14]) == [11, 10, 12, 13, 14]


def test_directories_bag_files_only_sorted_and_active_bags_named(tmp_path):
    for name in ('b.bag', 'a.bag', 'a.bag.pdf', 'a.bag.png', 'epuck_detection_rates.csv', 'c.bag.active', 'notes.txt'):
        (tmp_path / name).write_text('x')
    (tmp_path / 'd.bag').mkdir()
    bags, skipped = bag_files(str(tmp_path))
    assert [os.path.basename(p) for p in bags] == ['a.bag', 'b.bag']
    assert [os.path.basename(p) for p, _ in skipped] == ['c.bag.active'] and 'reindex' in skipped[0][1]


def run(argv):
    out = io.StringIO()
    status = analyse(parse_arguments(argv), out)
    return status, out.getvalue()


def test_missing_topics_zero_frames_broken_bags_and_identical_reruns(tmp_path, capsys):
    bags, output = tmp_path / 'bags', tmp_path / 'out'
    bags.mkdir()
    write_bag(str(bags / 'one.bag'), {0: {5: [(k, 0.0) for k in range(6)]}, 1: {5: [(k, 0.0) for k in range(9)]}},
              frames=12, views=False)                                                # camera 2 missing
    write_bag(str(bags / 'two.bag'), {0: {5: [(k, 0.0) for k in range(3)]}, 1: {}, 2: {6: [(0, 0.0)]}}, frames=3)
    write_bag(str(bags / 'empty.bag'), {}, frames=0)
    (bags / 'damaged.bag').write_bytes(b'#ROSBAG V2.0\n garbage')
    (bags / 'left.bag.active').write_bytes(b'')
    status, text = run([str(bags), '--output', str(output), '--tags', '8', '--cameras', '0', '1', 'camera_2'])
    assert status == 0, text
    lines = text.splitlines()
    assert any(line.startswith('[2/4] empty.bag') for line in lines) and 'no camera has frames' in text
    assert any(line.startswith('[1/4] damaged.bag: skipped: cannot read it') for line in lines)
    assert 'left.bag.active: skipped' in text
    one = [line for line in lines if '] one.bag' in line][0]
    assert 'frames camera_0 12, camera_1 12, camera_2 0' in one and 'no frames from camera_2' in one
    assert 'no /<camera>/view recorded for camera_0, camera_1' in one
    csv = (output / 'epuck_detection_rates.csv').read_text().splitlines()
    assert csv[0] == 'bag,camera,tag,frames,detected,rate,frames_in_view,detected_in_view,rate_in_view'
    assert 'one.bag,camera_0,5,12,6,0.500000,,,' in csv and 'one.bag,camera_1,5,12,9,0.750000,,,' in csv
    assert 'one.bag,camera_2,5,0,0,,,,' in csv                                     # no division by zero
    assert 'one.bag,mean,5,,,0.625000,,,' in csv
    assert 'two.bag,camera_0,5,3,3,1.000000,3,3,1.000000' in csv
    # In view: tag 6 was placed (by camera 2, in frame 0) for frames 0 and 1 only; every camera saw it there.
    assert 'two.bag,mean,5,,,0.333333,,,0.333333' in csv and 'two.bag,mean,6,,,0.111111,,,0.166667' in csv
    assert 'two.bag,camera_2,6,3,1,0.333333,2,1,0.500000' in csv
    ranked = lines[[k for k, line in enumerate(lines) if line.startswith('Tags by detection rate, best')][0] + 1]
    assert ranked.split()[:2] == ['5', '6'] and ranked.split()[2:] == ['0', '1', '2', '3', '4', '7']
    for stem in ('one.bag', 'two.bag', 'epuck_detection_rates', 'epuck_detection_rates_in_view'):
        for ext in ('.pdf', '.png'):
            assert (output / (stem + ext)).stat().st_size > 1000, stem + ext
    first = (output / 'epuck_detection_rates.csv').read_bytes()
    pdf = (output / 'epuck_detection_rates.pdf').read_bytes()
    # Again, with the outputs in the bag directory itself: none of them is read as a bag.
    cameras = ['--cameras', '0', '1', 'camera_2']
    status, again = run([str(bags), '--output', str(bags), '--tags', '8'] + cameras)
    status, again = run([str(bags), '--output', str(output), '--tags', '8'] + cameras)
    assert status == 0 and (output / 'epuck_detection_rates.csv').read_bytes() == first
    assert (output / 'epuck_detection_rates.pdf').read_bytes() == pdf
    assert '[1/4] damaged.bag' in again and 'pdf' not in again.split('Figures')[0]
    # By default, each bag's own cameras, whatever they are.
    status, own = run([str(bags), '--output', str(tmp_path / 'own'), '--tags', '8'])
    assert status == 0
    assert [line for line in own.splitlines() if '] one.bag' in line][0].endswith(
        'frames camera_0 12, camera_1 12; no /<camera>/view recorded for camera_0, camera_1 (no rate in view)')
    assert 'frames camera_0 3, camera_1 3, camera_2 3' in own


def test_bad_directories_one_clear_line(tmp_path, capsys):
    assert run([str(tmp_path / 'nowhere')])[0] == 2
    assert 'is not a directory' in capsys.readouterr().err
    assert run([str(tmp_path)])[0] == 2
    err = capsys.readouterr().err
    assert 'no .bag file in' in err and 'aruco_record.launch' in err


def test_frames_before_rosbag_recorded_every_tag_of_the_first_frame_are_left_out(tmp_path):
    """rosbag subscribes topic after topic: tag 3, seen by the tracker from the first frame, has its
    poses in the bag only from frame 4; tag 7 (first seen at frame 6) does not delay the start."""
    path = str(tmp_path / 'late.bag')
    with rosbag.Bag(path, 'w') as bag:
        for k in range(20):
            stamp = rospy.Time(T0) + rospy.Duration(k / 15.0)
            ids = [3] + ([7] if k >= 6 else [])
            bag.write('/camera_0/tracker/positions_stamped',
                      UInt32MultiArray(data=[stamp.secs, stamp.nsecs] + [v for j in ids for v in [j] + [0] * 8]), stamp)
            if k >= 4:
                bag.write('/camera_0/epuck_3/odom', odom(stamp), stamp)
            if k >= 7 and k % 2:
                bag.write('/camera_0/epuck_7/odom', odom(stamp), stamp)
    contents = read_bag(path)
    assert contents.settled['camera_0'] == pytest.approx(4 / 15.0, abs=1e-6)
    rates = camera_rates(contents.cameras, 'camera_0', [3, 7])
    assert rates.frames == 16 and rates.detected.tolist() == [16, 7]
    status, text = run([str(tmp_path), '--tags', '8'])
    assert status == 0 and 'left out at the start, until rosbag recorded every tag seen there: camera_0 0.3 s' in text


def test_settling_ends_with_the_burst_of_subscriptions():
    from tycho_aruco.bags import settle_time
    first = 10 ** 12
    detections = {j: (np.array([first + int(t * 1e9)]), np.zeros((1, 2))) for j, t in
                  ((1, 0.07), (2, 0.4), (3, 0.8), (4, 3.7), (5, 0.9))}
    assert settle_time({1, 2, 3, 4, 5, 9}, first, detections) == first + int(0.9e9)   # tag 4: held back, not late
    assert settle_time({4}, first, detections) == first
    assert settle_time(set(), first, detections) == first


def test_a_bag_of_the_tycho_recorder_counts_from_its_confirmed_start(tmp_path):
    from tycho_msgs.msg import RecorderState
    path = str(tmp_path / 'confirmed.bag')
    with rosbag.Bag(path, 'w') as bag:
        for k, state in ((0, 'starting'), (3, 'recording'), (17, 'stopping')):
            msg = RecorderState(state=state)
            msg.header.stamp = rospy.Time(T0) + rospy.Duration(k / 15.0)
            bag.write('/aruco_recorder/state', msg, msg.header.stamp)
        for k in range(20):
            stamp = rospy.Time(T0) + rospy.Duration(k / 15.0)
            bag.write('/camera_0/tracker/positions_stamped', UInt32MultiArray(data=[stamp.secs, stamp.nsecs, 3] + [0] * 8),
                      stamp)
            if k >= 2:
                bag.write('/camera_0/epuck_3/odom', odom(stamp), stamp)
    contents = read_bag(path)
    assert contents.confirmed and contents.settled['camera_0'] == pytest.approx(3 / 15.0, abs=1e-6)
    rates = camera_rates(contents.cameras, 'camera_0', [3])
    assert rates.frames == 14 and rates.detected.tolist() == [14]          # frames 3 … 16
    status, text = run([str(tmp_path), '--tags', '4'])
    assert "counted from the recorder's confirmed start (camera_0 0.2 s in)" in text


def test_a_recorder_that_never_confirmed_its_start_is_said(tmp_path):
    from tycho_msgs.msg import RecorderState
    path = str(tmp_path / 'failed.bag')
    with rosbag.Bag(path, 'w') as bag:
        for k, state, reason in ((0, 'starting', 'waiting'), (9, 'stopping', 'the recorders did not subscribe within 15 s')):
            msg = RecorderState(state=state, reason=reason)
            msg.header.stamp = rospy.Time(T0) + rospy.Duration(k / 15.0)
            bag.write('/aruco_recorder/state', msg, msg.header.stamp)
        for k in range(10):
            stamp = rospy.Time(T0) + rospy.Duration(k / 15.0)
            bag.write('/camera_0/tracker/positions_stamped', UInt32MultiArray(data=[stamp.secs, stamp.nsecs]), stamp)
    contents = read_bag(path)
    assert not contents.confirmed and 'did not subscribe' in contents.recorder_problem
    status, text = run([str(tmp_path), '--tags', '4'])
    assert 'its recorder never confirmed the start (the recorders did not subscribe within 15 s): record it again' in text
