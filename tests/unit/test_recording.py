"""The recorder's pieces without ROS: bag names, topic selection, the record command, the disk
check and the closing check."""
import os
import time


from tycho_recorder.recording import (SUMMARY_TOPICS, VIDEO_TOPICS, bag_paths, disk_problem, finish_bag, matching,
                                      record_command, video_topics)


def test_both_bags_share_one_timestamp():
    summary, video = bag_paths('/data', time.strptime('2026-12-15 10:20:59', '%Y-%m-%d %H:%M:%S'))
    assert summary == '/data/tycho-experiment-20261215-102059-summary.bag'
    assert video == '/data/tycho-experiment-20261215-102059-video.bag'
    # A second experiment in the same second: numbered, never the first one's bags.
    taken = {summary, video + '.active', '/data/tycho-experiment-20261215-102059-2-video.bag'}
    again = bag_paths('/data', time.strptime('2026-12-15 10:20:59', '%Y-%m-%d %H:%M:%S'), exists=taken.__contains__)
    assert again == ('/data/tycho-experiment-20261215-102059-3-summary.bag', '/data/tycho-experiment-20261215-102059-3-video.bag')


def test_default_topics_are_the_originals_and_what_the_aruco_analysis_and_reprocessing_need():
    topics = ['/camera_0/camera/image_rect_color/compressed', '/camera_12/camera/camera_info',
              '/camera_2/camera/image_rect_color', '/epuck_7/odometry/filtered', '/camera_1/tracker/positions_stamped',
              '/camera_1/epuck_33/odom', '/camera_1/tracker/marker_corners', '/camera_0/camera/image_rect_color',
              '/epuck_7/odometry/filtered/extra', '/tf', '/camera_2/view', '/camera_2/viewer', '/recorder/state',
              '/camera_0/calibration', '/a/b/calibration', '/fusion/ticks', '/fusion/ticks/x']
    # ... and what re-processing needs: the sub-pixel corners, the calibration in force, the fusion's ticks.
    assert matching(SUMMARY_TOPICS, topics) == ['/camera_0/calibration', '/camera_0/camera/image_rect_color/compressed',
                                                '/camera_1/epuck_33/odom', '/camera_1/tracker/marker_corners',
                                                '/camera_1/tracker/positions_stamped',
                                                '/camera_12/camera/camera_info', '/camera_2/view',
                                                '/epuck_7/odometry/filtered', '/fusion/ticks', '/recorder/state']
    assert matching(video_topics(VIDEO_TOPICS, ['camera_2']), topics) == ['/camera_12/camera/camera_info',
                                                                          '/camera_2/camera/image_rect_color']
    # Cameras of any name (the arena description's); the video bag of the cameras it marks record_video.
    named = ['/north_east/tracker/positions_stamped', '/centre/epuck_3/odom', '/centre/camera/image_rect_color',
             '/north_east/camera/image_rect_color', '/a/b/view', '/centre/view']
    assert matching(SUMMARY_TOPICS, named) == ['/centre/epuck_3/odom', '/centre/view',
                                               '/north_east/tracker/positions_stamped']
    assert matching(video_topics(VIDEO_TOPICS, ['centre', 'a.b']), named) == ['/centre/camera/image_rect_color']
    assert video_topics(VIDEO_TOPICS, []) == ['/([^/]+)/camera/camera_info']


def test_record_command():
    command = record_command('/usr/lib/rosbag/record', '/d/x.bag', ['/a', '/b_(.*)'], 'recorder_video_record', 1024)
    assert command == ['/usr/lib/rosbag/record', '--regex', '--output-name', '/d/x.bag', '--buffsize', '1024', '/a',
                       '/b_(.*)', '__name:=recorder_video_record']


def test_disk_check_names_the_directory_and_the_space(tmp_path):
    assert disk_problem(str(tmp_path), 0) is None
    problem = disk_problem(str(tmp_path), 1e18)
    assert problem.kind == 'disk space' and str(tmp_path) in problem.text and 'GB free' in problem.text
    assert disk_problem(str(tmp_path / 'missing'), 0).kind == 'output directory'


def test_a_bag_left_active_is_reindexed_and_renamed(tmp_path):
    closed, active, lost = (str(tmp_path / name) for name in ('closed.bag', 'active.bag', 'lost.bag'))
    open(closed, 'w').close()
    open(active + '.active', 'w').close()
    reindexed = []
    assert finish_bag(closed, reindexed.append) == (True, 'closed')
    assert finish_bag(active, reindexed.append) == (True, 'was left active: reindexed')
    assert reindexed == [active + '.active'] and os.path.exists(active) and not os.path.exists(active + '.active')
    ok, text = finish_bag(lost, reindexed.append)
    assert not ok and 'not written' in text

    def broken(path):
        raise ValueError('not a bag')
    open(lost + '.active', 'w').close()
    ok, text = finish_bag(lost, broken)
    assert not ok and 'could not be reindexed' in text and os.path.exists(lost + '.active')
