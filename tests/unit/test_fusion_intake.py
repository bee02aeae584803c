"""What the fusion takes from a camera frame: stamps checked against the clock, poses outside the
camera's view refused, views checked."""
import math

import numpy as np
import rospy
from geometry_msgs.msg import Point32, PolygonStamped

from tycho_common.checks import StampCheck
from tycho_common.odometry import tag_poses_message
from tycho_fusion.intake import CameraViews, InconsistentCameras, frame_measurements, joined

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
