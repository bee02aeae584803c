"""tycho_recorder.reprocess on summary bags written with the rosbag API (tycho_sim.summary_bag): the
new bag's poses against the simulator's truth, a corrected calibration, every frame fused, the
same poses again from a re-processed bag, bad input counted, and the errors."""
import io
import math
import os

import numpy as np
import pytest
import yaml

from tycho_common.params import read_params
from tycho_common.paths import package_dir
from tycho_fusion.config import FUSION_PARAMS
from tycho_recorder.reprocess import (ReprocessError, camera_odometry_bytes, made_again, output_path, reprocess,
                                      tick_times)
from tycho_sim.arena import calibration_values
from tycho_sim.summary_bag import write_summary_bag
from tycho_transformer.transformer import TRANSFORMER_PARAMS

CAMERAS = ['camera_0', 'camera_1', 'camera_2']
ROBOTS = 8
SECONDS = 8.0


def settings():
    path = os.path.join(package_dir('tycho_launchers', __file__), 'config', 'ukf_tycho_absolute.yaml')
    with open(path) as stream:
        values = yaml.safe_load(stream)
    values['tags'] = list(range(ROBOTS))
    return values


def run(bag, calibration_dir='', output=''):
    fusion = settings()
    transformer = read_params(TRANSFORMER_PARAMS, lambda name, default: {'yaw_estimate': 'square_fit'}.get(name, default))
    return reprocess(bag, CAMERAS, transformer, fusion, read_params(FUSION_PARAMS, lambda n, d: fusion.get(n, d)),
                     calibration_dir, output)


def poses(path):
    """({topic: {stamp ns: (x, y)}}, {topic: [calibration messages]}, {topic: connection header})."""
    import rosbag
    out, calibrations, headers = {}, {}, {}
    with rosbag.Bag(path) as bag:
        for topic, msg, _, header in bag.read_messages(return_connection_header=True):
            headers[topic] = header
            if topic.endswith('/calibration'):
                calibrations.setdefault(topic, []).append(msg)
            elif msg._type == 'nav_msgs/Odometry':
                out.setdefault(topic, {})[msg.header.stamp.to_nsec()] = (msg.pose.pose.position.x, msg.pose.pose.position.y)
    return out, calibrations, headers


def errors(found, truth, topic_of_tag):
    """Position errors (m) of the poses {topic: {stamp ns: (x, y)}} against the truth."""
    index = {int(round(s * 1e9)) // 1000000: k for k, s in enumerate(truth.stamps)}
    out = []
    for tag, rows in truth.poses.items():
        for stamp, (x, y) in found.get(topic_of_tag(tag), {}).items():
            k = index.get(stamp // 1000000)
            if k is not None:
                out.append(math.hypot(x - rows[k][0], y - rows[k][1]))
    return np.array(out)


@pytest.fixture(scope='module')
def recorded(tmp_path_factory):
    directory = tmp_path_factory.mktemp('reprocess')
    bag = str(directory / 'experiment-summary.bag')
    return bag, write_summary_bag(bag, SECONDS, robots=ROBOTS)


def test_the_new_bag_has_every_frame_fused_and_the_calibration_it_used(recorded):
    bag, truth = recorded
    summary = run(bag, output=bag[:-4] + '-a.bag')
    assert summary.output == bag[:-4] + '-a.bag' and summary.frames == {name: len(truth.stamps) for name in CAMERAS}
    found, calibrations, headers = poses(summary.output)
    fused = errors(found, truth, lambda tag: '/epuck_%d/odometry/filtered' % tag)
    # Every robot at every frame (the cameras share their stamps): but the first frames of a new track.
    assert len(fused) >= 0.97 * ROBOTS * len(truth.stamps) and summary.fused == sum(
        len(v) for t, v in found.items() if t.startswith('/epuck_'))
    assert np.sqrt(np.mean(fused ** 2)) < 0.5e-3 and fused.max() < 2e-3
    for name in CAMERAS:
        own = errors(found, truth, lambda tag: '/%s/epuck_%d/odom' % (name, tag))
        assert len(own) and np.percentile(own, 95) < 1e-3
        (message,) = calibrations['/%s/calibration' % name]
        assert message.path == '/simulated/%s_transformer.yaml' % name
        assert headers['/%s/calibration' % name]['latching'] == b'1' and headers['/%s/view' % name]['latching'] == b'1'
    # The fusion's record of its ticks: every frame of every camera taken once.
    import rosbag
    with rosbag.Bag(summary.output) as out:
        taken = [(c, s.to_nsec()) for _, m, _ in out.read_messages(topics=['/fusion/ticks'])
                 for c, s in zip(m.cameras, m.stamps)]
    assert len(taken) == len(set(taken)) and {c for c, _ in taken} == set(CAMERAS)
    assert len(taken) >= 0.99 * len(CAMERAS) * len(truth.stamps)
    assert os.path.getsize(summary.output) > os.path.getsize(bag)


def test_a_corrected_calibration_moves_that_camera_s_poses(recorded, tmp_path):
    bag, truth = recorded
    from tycho_sim.arena import load_layout
    _, cameras = load_layout()
    for camera in cameras:
        values = calibration_values(camera, (0.0, 0.0, 0.0))
        if camera.name == 'camera_1':
            values['camera_pose']['position'][0] += 0.005
        with open(str(tmp_path / ('%s_transformer.yaml' % camera.name)), 'w') as stream:
            yaml.safe_dump(values, stream)
    summary = run(bag, calibration_dir=str(tmp_path), output=str(tmp_path / 'moved.bag'))
    found, calibrations, _ = poses(summary.output)
    assert calibrations['/camera_1/calibration'][0].path == str(tmp_path / 'camera_1_transformer.yaml')
    index = {int(round(s * 1e9)) // 1000000: k for k, s in enumerate(truth.stamps)}
    shifts = [x - truth.poses[tag][index[stamp // 1000000]][0] for tag in truth.poses
              for stamp, (x, _) in found.get('/camera_1/epuck_%d/odom' % tag, {}).items()]
    assert len(shifts) and abs(np.median(shifts) - 0.005) < 0.5e-3
    assert np.percentile(errors(found, truth, lambda tag: '/camera_0/epuck_%d/odom' % tag), 95) < 1e-3


def test_a_reprocessed_bag_reprocessed_again_gives_the_same_poses(recorded, tmp_path):
    bag, _ = recorded
    first = run(bag, output=str(tmp_path / 'first.bag'))
    second = run(first.output, output=str(tmp_path / 'second.bag'))
    a, _, _ = poses(first.output)
    b, _, _ = poses(second.output)
    fused = [t for t in a if t.startswith('/epuck_')]
    assert fused and all(set(a[t]) == set(b[t]) for t in fused)
    # The frames of one tick come in another order (floating-point rounding only).
    assert max(math.hypot(a[t][k][0] - b[t][k][0], a[t][k][1] - b[t][k][1]) for t in fused for k in a[t]) < 1e-9


def test_a_camera_tracked_again_from_its_video_bag(tmp_path):
    import rosbag
    bag, video = str(tmp_path / 'summary.bag'), str(tmp_path / 'video.bag')
    truth = write_summary_bag(bag, 3.0, robots=6, video=video)
    path = os.path.join(package_dir('tycho_launchers', __file__), 'config', 'tracker_detector.yaml')
    with open(path) as stream:
        tracker = yaml.safe_load(stream)
    fusion = settings()
    transformer = read_params(TRANSFORMER_PARAMS, lambda name, default: default)
    summary = reprocess(bag, CAMERAS, transformer, fusion, read_params(FUSION_PARAMS, lambda n, d: fusion.get(n, d)),
                        output=str(tmp_path / 'out.bag'), video_bag=video, tracker_config=tracker)
    found, _, _ = poses(summary.output)
    own = errors(found, truth, lambda tag: '/camera_2/epuck_%d/odom' % tag)
    recorded_corners, _, _ = poses(run(bag, output=str(tmp_path / 'corners.bag')).output)
    # About as many poses as from the corners of the tags it sees whole (the tracker misses some at the edge).
    assert len(own) >= 0.9 * len(errors(recorded_corners, truth, lambda tag: '/camera_2/epuck_%d/odom' % tag))
    assert np.percentile(own, 95) < 1e-3
    # Camera 2's tracker outputs are the new ones (found in its images), the others' the recorded ones.
    with rosbag.Bag(bag) as old, rosbag.Bag(summary.output) as new:
        recorded = {t: [m.corners for _, m, _ in old.read_messages(topics=[t])]
                    for t in ('/camera_1/tracker/marker_corners', '/camera_2/tracker/marker_corners')}
        made = {t: [m.corners for _, m, _ in new.read_messages(topics=[t])] for t in recorded}
        assert new.get_message_count('/camera_2/tracker/positions_stamped') == len(truth.stamps)
    assert made['/camera_1/tracker/marker_corners'] == recorded['/camera_1/tracker/marker_corners']
    assert len(made['/camera_2/tracker/marker_corners']) == len(truth.stamps)
    assert made['/camera_2/tracker/marker_corners'] != recorded['/camera_2/tracker/marker_corners']
    with pytest.raises(ReprocessError, match='has no images of'):
        reprocess(bag, CAMERAS, transformer, fusion, read_params(FUSION_PARAMS, lambda n, d: fusion.get(n, d)),
                  output=str(tmp_path / 'none.bag'), video_bag=bag)


def test_bad_frames_are_counted_not_fatal(tmp_path):
    import genpy
    import rosbag
    from tycho_msgs.msg import MarkerCorners
    bag = str(tmp_path / 'bad.bag')
    write_summary_bag(bag, 2.0, robots=4)
    with rosbag.Bag(bag, 'a') as out:
        stamp = genpy.Time(100, 500000000)
        for ids, corners, at in (([3], [1.0] * 7, stamp),                         # 7 corner values for one marker
                                 ([3], [float('nan')] * 8, stamp),                # not finite
                                 ([3], [10.0, 10.0, 30.0, 10.0, 30.0, 30.0, 10.0, 30.0], genpy.Time(0, 0)),  # stamp unset
                                 ([3], [10.0] * 8, genpy.Time(10 ** 9, 0))):      # far in the future
            message = MarkerCorners(width=1620, height=1220, ids=ids, corners=corners)
            message.header.stamp = at
            out.write('/camera_0/tracker/marker_corners', message, stamp)
    summary = run(bag, output=str(tmp_path / 'out.bag'))
    kinds = summary.problems['camera_0']
    assert {'corners length', 'stamp zero', 'stamp future'} <= set(kinds), kinds
    assert summary.fused > 0


def test_what_cannot_be_reprocessed_says_why(recorded, tmp_path):
    bag, _ = recorded
    with pytest.raises(ReprocessError, match='no such bag'):
        run(str(tmp_path / 'none.bag'))
    with pytest.raises(ReprocessError, match='no calibration of camera_0'):
        run(bag, calibration_dir=str(tmp_path), output=str(tmp_path / 'x.bag'))
    with pytest.raises(ReprocessError, match='is the bag being re-processed'):
        run(bag, output=bag)
    assert not os.path.exists(str(tmp_path / 'x.bag')) and not os.path.exists(str(tmp_path / 'x.bag.active'))
    import rosbag
    empty = str(tmp_path / 'empty.bag')
    with rosbag.Bag(empty, 'w'):
        pass
    with pytest.raises(ReprocessError, match='no tracker output of camera_0'):
        run(empty)


def test_output_paths_never_overwrite(tmp_path):
    bag = str(tmp_path / 'a-summary.bag')
    open(bag, 'w').close()
    assert output_path(bag) == str(tmp_path / 'a-summary-reprocessed.bag')
    open(str(tmp_path / 'a-summary-reprocessed.bag'), 'w').close()
    open(str(tmp_path / 'a-summary-reprocessed-2.bag.active'), 'w').close()
    assert output_path(bag) == str(tmp_path / 'a-summary-reprocessed-3.bag')
    with pytest.raises(ReprocessError, match='exists'):
        output_path(bag, str(tmp_path / 'a-summary-reprocessed.bag'))


def test_ticks_are_where_the_outputs_were_recorded_and_regular_between():
    period = 1.0 / 30.0
    recorded = [10.001, 10.0012, 10.0345, 10.2]       # two ticks' outputs, then one after a gap
    ticks = tick_times(recorded, period, 10.0, 10.3, exact=False)
    assert ticks[0] == 10.001 and 10.0345 in ticks and 10.2 in ticks and 10.0012 not in ticks
    assert np.all(np.diff(ticks) > period / 2.0) and np.all(np.diff(ticks) < 1.5 * period)
    assert ticks[-1] > 10.3 - period and ticks[-1] <= 10.3 + period / 2.0
    assert np.allclose(tick_times([], period, 5.0, 6.0), 5.0 + period * np.arange(31))
    # The fusion's record: as it is (two ticks at one time: the fusion catching up), then regular.
    exact = tick_times([10.0, 10.0, 10.0345], period, 10.0, 10.1)
    assert list(exact[:3]) == [10.0, 10.0, 10.0345] and np.allclose(exact[3:], 10.0345 + period * np.arange(1, 3))


def test_camera_poses_are_serialised_as_the_transformer_publishes_them():
    import genpy
    from tycho_common.odometry import planar_odometry
    covariance = np.arange(36) * 1e-7
    poses = [(3, 0.5, -0.25, 2.5), (7, 1.0, 2.0, -3.0)]
    found = camera_odometry_bytes((12, 345), 'odom', [p[0] for p in poses], [p[1:] for p in poses], covariance)
    assert len(found) == 2
    for (tag, x, y, yaw), data in zip(poses, found):
        buffer = io.BytesIO()
        planar_odometry(genpy.Time(12, 345), 'odom', 'base_link_%d' % tag, x, y, yaw, covariance).serialize(buffer)
        assert data == buffer.getvalue()


def test_what_is_made_again():
    assert made_again('/epuck_3/odometry/filtered') and made_again('/camera_1/epuck_3/odom')
    assert made_again('/camera_1/calibration') and made_again('/camera_1/view') and made_again('/camera_1/tag_poses')
    assert not made_again('/camera_1/tracker/marker_corners') and not made_again('/recorder/state')
    assert not made_again('/camera_1/camera/image_rect_color/compressed')


def test_the_recorded_span_holds_the_first_and_last_messages_to_the_nanosecond(tmp_path):
    import genpy
    import rosbag
    from sensor_msgs.msg import CameraInfo
    from tycho_recorder.reprocess import recorded_span
    path = str(tmp_path / 'span.bag')
    times = [genpy.Time(1797851512, 999999999), genpy.Time(1797851513, 66666666), genpy.Time(1797851513, 366666666)]
    with rosbag.Bag(path, 'w') as bag:
        for t in times:
            bag.write('/camera_2/camera/camera_info', CameraInfo(), t)
    with rosbag.Bag(path) as bag:
        # What float seconds lose: the first time rounds up, the last down.
        assert genpy.Time.from_sec(bag.get_start_time()) > times[0] and genpy.Time.from_sec(bag.get_end_time()) < times[-1]
        start, end = recorded_span(bag)
        assert [t for _, _, t in bag.read_messages(start_time=start, end_time=end)] == times
