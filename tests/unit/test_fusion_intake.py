"""What the fusion takes from a camera frame: stamps checked against the clock, poses outside the
camera's view refused, views checked."""
import math

import numpy as np
import rospy
from geometry_msgs.msg import Point32, PolygonStamped

from tycho_common.checks import StampCheck
from tycho_common.odometry import tag_poses_message
from tycho_fusion.intake import CameraViews, InconsistentCameras, WaitingFrames, frame_measurements, joined

COVARIANCE = [1e-6, 0, 0, 0, 1e-6, 0, 0, 0, 1e-6]
STAMPS = StampCheck(max_future=0.1, max_age=5.0)


def view(points, frame='odom'):
    msg = PolygonStamped()
    msg.header.frame_id = frame
    msg.polygon.points = [Point32(x, y, 0.0) for x, y in points]
    return msg


def test_views_are_checked_and_poses_outside_their_camera_refused():
    views = CameraViews(3, 'odom', margin=0.1)
    assert views.inside(0, [[20532.0, -22224.0]]).tolist() == [True]        # no view known yet
    assert views.update(0, view([(0, 0), (1, 0), (1, 1), (0, 1)], frame='map'), 'v').kind == 'view frame'
    assert views.update(0, view([(0, 0), (1, 0)]), 'v').kind == 'view shape'
    assert views.update(0, view([(0, 0), (1, 0), (math.nan, 1)]), 'v').kind == 'view shape'
    assert views.update(0, view([(0, 0), (1, 0), (1, 1), (0, 1)]), 'v') is None
    assert views.update(1, view([(2, 0), (3, 0), (3, 1), (2, 1)]), 'v') is None
    points = [[0.5, 0.5], [1.05, 0.5], [2.5, 0.5], [20532.0, -22224.0]]
    assert views.inside(0, points).tolist() == [True, True, False, False]
    assert views.inside(1, points).tolist() == [False, False, True, False]
    assert views.inside(2, points).tolist() == [True, True, True, False]    # its own unknown: any known


def test_a_frame_becomes_measurements_of_its_tags_in_view():
    views = CameraViews(3, 'odom')
    views.update(2, view([(-1, -1), (1, -1), (1, 1), (-1, 1)]), 'v')
    msg = tag_poses_message(rospy.Time(100, 500000000), 'odom', [(3, 0.1, 0.2, 0.3), (9, 5.0, 0.0, 0.0)], COVARIANCE)
    frame, problems = frame_measurements(2, msg, 100.6, STAMPS, views, 'fusion: /camera_2/tag_poses')
    assert frame.tag_ids.tolist() == [3] and frame.sensors.tolist() == [2] and frame.stamps.tolist() == [100.5]
    assert (frame.x[0], frame.y[0], frame.yaw[0]) == (0.1, 0.2, 0.3) and frame.frame_ids == ['odom']
    assert np.allclose(frame.covariances[0], np.eye(3) * 1e-6)
    assert [p.kind for p in problems] == ['outside the view'] and 'tag 9 at (5.000, 0.000)' in problems[0].text
    both = joined([frame, frame])
    assert both.tag_ids.tolist() == [3, 3] and both.frame_ids == ['odom', 'odom']
    empty, problems = frame_measurements(2, tag_poses_message(rospy.Time(100), 'odom', [], COVARIANCE), 100.0, STAMPS,
                                         views, 'x')
    assert len(empty.tag_ids) == 0 and problems == []


def test_a_frame_with_a_bad_stamp_is_refused_whole():
    views = CameraViews(1, 'odom')
    for secs, nsecs in ((0, 0), (100 + 86400, 0), (10, 0)):
        stamp = rospy.Time()
        stamp.secs, stamp.nsecs = secs, nsecs
        frame, problems = frame_measurements(0, tag_poses_message(stamp, 'odom', [(3, 0, 0, 0)], COVARIANCE), 100.0,
                                             STAMPS, views, 'x')
        assert frame is None and len(problems) == 1


def test_a_frame_holds_one_pose_per_tag_and_a_bounded_number_of_poses():
    from tycho_fusion.intake import MAX_FRAME_POSES
    views = CameraViews(1, 'odom')
    poses = [(3, 0.1, 0.2, 0.3), (5, 0.0, 0.0, 0.0), (3, 0.5, 0.2, 0.3)] + [(9, 1.0, 1.0, 0.0)] * 4
    frame, problems = frame_measurements(0, tag_poses_message(rospy.Time(100), 'odom', poses, COVARIANCE), 100.0,
                                         STAMPS, views, 'x')
    assert frame.tag_ids.tolist() == [5]
    assert [p.kind for p in problems] == ['repeated tag'] and 'tag 3, 9 more than once' in problems[0].text
    flood = tag_poses_message(rospy.Time(100), 'odom', [(7, 0.0, 0.0, 0.0)] * (MAX_FRAME_POSES + 1), COVARIANCE)
    frame, problems = frame_measurements(0, flood, 100.0, STAMPS, views, 'x')
    assert frame is None and [p.kind for p in problems] == ['too many poses']
    # Many poses outside the view: one problem line, naming a few of them.
    views.update(0, view([(-1, -1), (1, -1), (1, 1), (-1, 1)]), 'v')
    far = tag_poses_message(rospy.Time(100), 'odom', [(j, 5.0, 0.0, 0.0) for j in range(40)], COVARIANCE)
    frame, problems = frame_measurements(0, far, 100.0, STAMPS, views, 'x')
    assert len(frame.tag_ids) == 0 and len(problems) == 1
    assert 'tag 0, 1, 2, 3, 4 and 35 more outside' in problems[0].text


def test_cameras_the_consistency_monitor_has_in_error_are_left_out_until_they_agree():
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    cameras = InconsistentCameras(['camera_0', 'camera_1'])

    def array(*statuses):
        return DiagnosticArray(status=[DiagnosticStatus(name=name, hardware_id=hw, level=level, message=text)
                                       for name, hw, level, text in statuses])
    bumped = ('consistency: consistency', 'camera_1', 2, 'up to 14.0 mm off the other cameras')
    assert cameras.update(array(bumped, ('camera_1/tracker: tracker', 'camera_1', 2, 'no images'),
                                ('consistency: consistency', 'camera_9', 2, 'not ours'))) == [
        ('camera_1', True, 'up to 14.0 mm off the other cameras')]
    assert cameras.left_out('camera_1') and not cameras.left_out('camera_0')
    assert cameras.update(array(bumped)) == []
    # A tracker's ERROR is not the monitor's; WARN (a few millimetres) still counts.
    assert cameras.update(array(('/consistency: consistency', 'camera_1', 1, 'up to 3.0 mm off'))) == [
        ('camera_1', False, 'up to 3.0 mm off')]
    assert not cameras.left_out('camera_1')


def test_frames_of_synchronised_cameras_are_fused_when_the_last_of_their_stamp_is_in():
    period = 1 / 15.0
    waiting = WaitingFrames(3)
    released = []
    for k in range(4):
        stamp = 10.0 + k * period
        for camera in range(3):
            now = stamp + 0.03 + 0.01 * camera        # camera 2 is the slowest
            released.append((k, camera, waiting.arrived(camera, stamp, (camera, k), now)))
    # The first round waits for the tick (no camera's period is known yet), every later one for its
    # slowest camera only.
    assert [r for _, _, r in released[:5]] == [[]] * 5
    assert released[5][2] == [(0, 0), (1, 0), (2, 0), (0, 1), (1, 1), (2, 1)]
    assert [r for _, _, r in released[6:]] == [[], [], [(0, 2), (1, 2), (2, 2)], [], [], [(0, 3), (1, 3), (2, 3)]]
    assert waiting.take_due(10.0 + 4 * period) == []
    # A tick between two cameras' frames of one time leaves them waiting for the last: the tag's pose at
    # that time is published with every camera that saw it.
    stamp = 10.0 + 4 * period
    assert waiting.arrived(0, stamp, (0, 4), stamp + 0.03) == []
    assert waiting.take_due(stamp + 0.035) == []
    assert waiting.arrived(1, stamp, (1, 4), stamp + 0.04) == []
    assert waiting.arrived(2, stamp, (2, 4), stamp + 0.05) == [(0, 4), (1, 4), (2, 4)]
    # Camera 2's frame is lost: the others go at the first tick max_wait after they came.
    stamp += period
    waiting.arrived(0, stamp, (0, 5), stamp + 0.03)
    waiting.arrived(1, stamp, (1, 5), stamp + 0.04)
    assert waiting.take_due(stamp + 0.03 + waiting.max_wait - 0.001) == []
    assert waiting.take_due(stamp + 0.04 + waiting.max_wait) == [(0, 5), (1, 5)]


def test_free_running_cameras_are_fused_as_their_frames_come_and_a_quiet_camera_holds_nothing_back():
    period = 1 / 15.0
    waiting = WaitingFrames(2, live_for=0.5)
    for k in range(3):
        waiting.arrived(0, 10.0 + k * period, (0, k), 10.02 + k * period)
        waiting.arrived(1, 10.0 + (k + 0.5) * period, (1, k), 10.02 + (k + 0.5) * period)
    waiting.take_due(11.0)
    # Camera 1's next frame is due half a period after camera 0's: camera 0's is complete at once.
    assert waiting.arrived(0, 10.0 + 3 * period, (0, 3), 10.02 + 3 * period) == [(0, 3)]
    assert waiting.arrived(1, 10.0 + 3.5 * period, (1, 3), 10.02 + 3.5 * period) == [(1, 3)]
    # Camera 1 stops: camera 0 waits for it (its next frame would be earlier than camera 0's at 5 and 6)...
    assert waiting.arrived(0, 10.0 + 4 * period, (0, 4), 10.02 + 4 * period) == [(0, 4)]
    assert waiting.arrived(0, 10.0 + 5 * period, (0, 5), 10.02 + 5 * period) == []
    # ... until a tick max_wait after it came takes it, and after live_for camera 0 is on its own again.
    came = 10.02 + 5 * period
    assert waiting.take_due(came + 0.05) == [] and waiting.take_due(came + waiting.max_wait) == [(0, 5)]
    late = 10.0 + 3.5 * period + 0.6
    assert waiting.arrived(0, late, (0, 'late'), late + 0.02) == [(0, 'late')]
    waiting.reset()
    assert waiting.arrived(0, late + period, (0, 'again'), late + period + 0.02) == []
    assert waiting.take_due(late + period + 0.02 + waiting.max_wait) == [(0, 'again')]
