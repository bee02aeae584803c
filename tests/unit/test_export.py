"""The trajectory export on summary bags written with the rosbag API, with known content: every value
of the tables read back as it was in the bag (CSV and Parquet), which cameras saw a robot and when it
was stale, the per-robot summary, the plot, and what the command says of bags it cannot export."""
import csv
import io
import math
import os
import sys
import types

import cv2
import numpy as np
import pytest
import rosbag
import rospy
import yaml
from nav_msgs.msg import Odometry

from tycho_common.odometry import planar_odometry
from tycho_msgs.msg import CalibrationFile, RecorderState
from tycho_recorder.export import (CAMERA_POSE_COLUMNS, DEFAULTS, POSE_COLUMNS, ROBOT_COLUMNS, Progress, main,
                                   path_length, read_poses)

T0 = 1800000000
START = 0.5          # s after T0: the recorder's confirmed start
CALIBRATIONS = ((0.0, 0.00123), (4.0, 0.00124))     # (s after T0, scale_factor) of camera_0's calibrations


def stamp_at(t):
    return rospy.Time(T0) + rospy.Duration.from_sec(t)


def odometry(t, x, y, yaw, variances):
    covariance = [0.0] * 36
    covariance[0], covariance[7], covariance[35] = variances
    return planar_odometry(stamp_at(t), 'odom', 'base_link', x, y, yaw, covariance)


def write_summary_bag(path, seed=0):
    """Robot 1 drives along x at 0.1 m/s for 10 s, fused at 30 Hz except between 3 and 5 s; camera_0
    sees it at 15 Hz throughout. Robot 2 stands at random places, fused at 30 Hz; camera_1 sees it until
    6 s (after 7 s its outputs are stale). Returns {(topic, stamp ns): Odometry} of the fused outputs."""
    rng = np.random.default_rng(seed)
    fused = {}
    with rosbag.Bag(path, 'w') as bag:
        for t, state in ((0.2, 'starting'), (START, 'recording'), (10.0, 'stopping')):
            msg = RecorderState(state=state)
            msg.header.stamp = stamp_at(t)
            bag.write('/recorder/state', msg, stamp_at(t))
        for t, scale in CALIBRATIONS:      # camera_0's file, and a new one during the run
            msg = CalibrationFile(path='/lab/camera_0_transformer.yaml', yaml='scale_factor: %r\n' % scale)
            msg.header.stamp = stamp_at(t)
            bag.write('/camera_0/calibration', msg, stamp_at(max(t, 0.3)))
        for k in range(300):
            t = k / 30.0
            if not 3.0 <= t < 5.0:
                msg = odometry(t, 0.1 * t + rng.normal(0, 1e-4), 0.25, 0.0, rng.uniform(1e-8, 1e-6, 3))
                bag.write('/epuck_1/odometry/filtered', msg, msg.header.stamp)
                fused[('/epuck_1/odometry/filtered', msg.header.stamp.to_nsec())] = msg
            msg = odometry(t, rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-math.pi, math.pi),
                           rng.uniform(1e-8, 1e-6, 3))
            bag.write('/epuck_2/odometry/filtered', msg, msg.header.stamp)
            fused[('/epuck_2/odometry/filtered', msg.header.stamp.to_nsec())] = msg
            if k % 2 == 0:
                bag.write('/camera_0/epuck_1/odom', odometry(t, 0.1 * t, 0.25, 0.0, (1e-7,) * 3), stamp_at(t))
                if t < 6.0:
                    bag.write('/camera_1/epuck_2/odom', odometry(t, 0.0, 0.0, 0.0, (1e-7,) * 3), stamp_at(t))
    return fused


def read_csv(path):
    with open(path) as stream:
        return list(csv.DictReader(stream))


@pytest.fixture
def summary_bag(tmp_path):
    path = str(tmp_path / 'tycho-experiment-20261220-101500-summary.bag')
    return path, write_summary_bag(path)


def test_every_value_of_the_pose_table_is_the_bags(summary_bag, tmp_path):
    path, fused = summary_bag
    out = io.StringIO()
    assert main([path, '--quiet', '--camera-poses'], out=out) == 0
    stem = path[:-len('.bag')]
    rows = read_csv(stem + '-poses.csv')
    assert list(rows[0]) == POSE_COLUMNS and len(rows) == len(fused)
    assert [int(r['stamp_ns']) for r in rows] == sorted(int(r['stamp_ns']) for r in rows)
    for row in rows:
        msg = fused[('/epuck_%s/odometry/filtered' % row['robot'], int(row['stamp_ns']))]
        q = msg.pose.pose.orientation
        assert float(row['x']) == msg.pose.pose.position.x and float(row['y']) == msg.pose.pose.position.y
        assert float(row['yaw']) == math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
        assert [float(row[c]) for c in ('var_x', 'var_y', 'var_yaw')] == [msg.pose.covariance[i] for i in (0, 7, 35)]
        assert float(row['time']) == pytest.approx((int(row['stamp_ns']) - T0 * 10 ** 9 - int(START * 1e9)) * 1e-9,
                                                   abs=1e-9)
    camera_rows = read_csv(stem + '-camera-poses.csv')
    assert list(camera_rows[0]) == CAMERA_POSE_COLUMNS and len(camera_rows) == 150 + 90
    assert 'trajectories.png' in out.getvalue()


def test_a_bag_read_in_two_processes_gives_the_same_poses(summary_bag):
    path, _ = summary_bag
    calls = []
    alone, split = read_poses(path), read_poses(path, lambda done, total: calls.append((done, total)), split_above=0)
    assert split.start_ns == alone.start_ns and sorted(split.fused) == [1, 2] and sorted(split.cameras) == sorted(alone.cameras)
    for mine, theirs in ((alone.fused, split.fused), (alone.cameras, split.cameras)):
        for key in mine:
            assert np.array_equal(mine[key].stamps, theirs[key].stamps) and np.array_equal(mine[key].values, theirs[key].values)
    assert calls[-1] == (780, 780) and all(done < total for done, total in calls[:-1])


def test_which_cameras_saw_a_robot_and_when_it_was_stale(summary_bag):
    path, _ = summary_bag
    assert main([path, '--quiet']) == 0
    rows = read_csv(path[:-len('.bag')] + '-poses.csv')

    def at(robot, t):
        ns = (rospy.Time(T0) + rospy.Duration.from_sec(t)).to_nsec()
        return next(r for r in rows if r['robot'] == str(robot) and int(r['stamp_ns']) == ns)
    assert at(1, 1.0)['cameras'] == 'camera_0' and at(1, 1.0)['stale'] == 'False'
    assert at(1, 1.0 + 1 / 30.0)['cameras'] == 'camera_0'      # the camera's image 33 ms before
    assert at(2, 5.0)['cameras'] == 'camera_1' and at(2, 6.5)['cameras'] == ''
    assert at(2, 6.5)['stale'] == 'False'                      # unseen for 0.5 s: not stale yet
    assert at(2, 7.5)['stale'] == 'True' and at(2, 9.9)['stale'] == 'True'


def test_the_calibrations_the_bag_recorded_become_calibration_files(summary_bag):
    path, _ = summary_bag
    assert main([path, '--quiet']) == 0
    directory = path[:-len('.bag')] + '-calibration'
    assert sorted(os.listdir(directory)) == ['camera_0_transformer.3.500s.yaml', 'camera_0_transformer.yaml']
    for name, (_, scale) in zip(('camera_0_transformer.yaml', 'camera_0_transformer.3.500s.yaml'), CALIBRATIONS):
        with open(os.path.join(directory, name)) as stream:
            text = stream.read()
        assert yaml.safe_load(text) == {'scale_factor': scale} and '/lab/camera_0_transformer.yaml' in text


def test_the_robot_summary(summary_bag):
    path, _ = summary_bag
    assert main([path, '--quiet']) == 0
    robots = {int(r['robot']): r for r in read_csv(path[:-len('.bag')] + '-robots.csv')}
    assert list(next(iter(robots.values()))) == ROBOT_COLUMNS
    one, two = robots[1], robots[2]
    assert int(one['outputs']) == 240 and int(one['stale_outputs']) == 0
    assert int(one['gaps']) == 1 and float(one['longest_gap']) == pytest.approx(2.0 + 1 / 30.0, abs=1e-6)
    assert float(one['tracked']) == pytest.approx(10.0 - 1 / 30.0 - 2.0 - 1 / 30.0, abs=1e-6)
    # 0.1 m/s for the 10 s less the first and last half-step of the averaging: within 5 mm of 0.95 m.
    assert float(one['distance']) == pytest.approx(0.95, abs=5e-3)
    assert float(one['first']) == pytest.approx(-START) and float(one['last']) == pytest.approx(299 / 30.0 - START)
    stale = sum(1 for k in range(300) if (k - 178) / 30.0 > 1.0)     # camera_1's last image: 178/30 s
    assert int(two['stale_outputs']) == stale and int(two['gaps']) == 0


def test_path_length_averages_the_jitter_of_a_robot_that_stands():
    rng = np.random.default_rng(1)
    times = np.arange(0, 600, 1 / 30.0)
    standing = rng.normal(0, 0.3e-3, (len(times), 2))
    raw = float(np.sum(np.hypot(*np.diff(standing, axis=0).T)))
    assert raw > 9.0 and path_length(times, standing, DEFAULTS.distance_step) < 0.2


def test_parquet_tables_hold_the_same_values(summary_bag):
    pandas = pytest.importorskip('pandas')
    pytest.importorskip('pyarrow')
    path, fused = summary_bag
    assert main([path, '--quiet', '--format', 'parquet']) == 0
    table = pandas.read_parquet(path[:-len('.bag')] + '-poses.parquet')
    assert list(table.columns) == POSE_COLUMNS and len(table) == len(fused)
    for row in table.itertuples():
        msg = fused[('/epuck_%d/odometry/filtered' % row.robot, row.stamp_ns)]
        assert (row.x, row.y, row.var_x) == (msg.pose.pose.position.x, msg.pose.pose.position.y, msg.pose.covariance[0])
    assert table['stale'].dtype.name == 'boolean'


def test_the_plot_shows_the_trajectories(summary_bag):
    path, _ = summary_bag
    assert main([path, '--quiet']) == 0
    image = cv2.imread(path[:-len('.bag')] + '-trajectories.png')
    assert image is not None and image.shape[0] > 1000
    coloured = np.any(np.abs(image.astype(int) - image.mean(axis=2, keepdims=True)) > 30, axis=2)
    assert np.count_nonzero(coloured) > 5000      # the robots' lines, not just the black axes and grey grid
    with open(path[:-len('.bag')] + '-trajectories.pdf', 'rb') as stream:
        assert stream.read(5) == b'%PDF-'


def test_bags_it_cannot_export_are_named(tmp_path, summary_bag):
    path, _ = summary_bag
    directory = os.path.dirname(path)
    video = str(tmp_path / 'tycho-experiment-20261220-101500-video.bag')
    with rosbag.Bag(video, 'w') as bag:
        bag.write('/camera_2/camera/camera_info', Odometry(), rospy.Time(T0))
    open(str(tmp_path / 'tycho-experiment-20261220-111500-summary.bag.active'), 'w').close()
    output = tmp_path / 'exported'
    out, err = io.StringIO(), io.StringIO()
    assert main([directory, '--quiet', '--output', str(output)], out=out, err=err) == 0
    assert 'summary.bag.active: skipped: still being recorded' in out.getvalue()
    assert 'video.bag: skipped: no fused poses' in out.getvalue()
    assert sorted(os.listdir(str(output))) == sorted('tycho-experiment-20261220-101500-summary-' + s for s in
                                                     ('poses.csv', 'robots.csv', 'trajectories.png',
                                                      'trajectories.pdf', 'calibration'))
    out, err = io.StringIO(), io.StringIO()
    assert main([video, str(tmp_path / 'missing.bag'), '--quiet'], out=out, err=err) == 1
    assert 'video.bag: no fused poses' in err.getvalue() and 'missing.bag: no such bag' in err.getvalue()
    truncated = str(tmp_path / 'truncated.bag')
    with open(path, 'rb') as source, open(truncated, 'wb') as target:
        target.write(source.read()[:3000])
    err = io.StringIO()
    assert main([truncated, '--quiet'], out=io.StringIO(), err=err) == 1
    assert 'truncated.bag: cannot be read' in err.getvalue() and 'reindex' in err.getvalue()


def test_missing_or_old_libraries_name_the_fix(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, 'pyarrow', None)
    with pytest.raises(SystemExit) as exit_status:
        main(['x.bag', '--format', 'parquet'])
    assert exit_status.value.code == 2 and 'pip install pyarrow' in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(['x.bag', '--max-gap', 'nan'])
    monkeypatch.setitem(sys.modules, 'pandas', types.SimpleNamespace(__version__='0.25.3'))   # Ubuntu 20.04's
    with pytest.raises(SystemExit) as exit_status:
        main(['x.bag'])
    assert exit_status.value.code == 2 and 'pandas 1.1 or newer (0.25.3)' in capsys.readouterr().err


def test_progress_says_how_far_at_most_once_a_second():
    stream, now = io.StringIO(), [0.0]
    progress = Progress('a.bag', stream, clock=lambda: now[0])
    for done in range(0, 1000, 10):
        now[0] = done / 100.0
        progress(done, 1000)
    progress(1000, 1000)
    lines = stream.getvalue().splitlines()
    assert 9 <= len(lines) <= 12 and lines[-1] == 'a.bag: 100 % of 1000 messages'
