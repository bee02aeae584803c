"""Re-processing a recorded experiment: an experiment recorded (recorder, both bags) with camera 1
calibrated 5 mm wrong, re-fused (reprocess.launch) with the calibration in force — the recorded poses
come back — and with the right one — camera 1 and the fused poses as accurate as the other cameras';
and camera 2 tracked again from the video bag."""
import math
import os
import shutil

import numpy as np
import pytest
import yaml

from conftest import ORIGIN_ARG
from ros_helpers import clear_parameters, wait_for_log
from tycho_common.probe import SimClock, TopicRecorder
from tycho_common.processes import Launches, stop_group
from tycho_sim import evaluation

pytestmark = pytest.mark.integration
ROBOTS = 8
CAMERAS = ['camera_%d' % i for i in range(3)]
SHIFT = 0.005      # m: camera 1's calibration is this far off in x
CORNERS = '/%s/tracker/marker_corners'   # a camera's tracker frames, as the summary bag holds them


def bag_odometry(path):
    """bag_odometry's cameras and fused poses, and {topic: [calibration messages]} of a summary bag."""
    import rosbag
    cameras, fused = evaluation.bag_odometry(path)
    with rosbag.Bag(path) as bag:
        topics = [t for t in bag.get_type_and_topic_info().topics if t.endswith('/calibration')]
        calibrations = {}
        for topic, msg, _ in bag.read_messages(topics=topics):
            calibrations.setdefault(topic, []).append(msg)
    return cameras, fused, calibrations


def keyed(messages, start=0):
    """{(tag, stamp ns): (x, y, yaw)} of {tag: [Odometry]} stamped from `start` (ns) on."""
    from tycho_common.odometry import yaw_of
    return {(tag, m.header.stamp.to_nsec()): (m.pose.pose.position.x, m.pose.pose.position.y, yaw_of(m.pose.pose.orientation))
            for tag, msgs in messages.items() for m in msgs if m.header.stamp.to_nsec() >= start}


def within_both(live, again, before):
    """`live` and `again` ({(tag, stamp ns): pose}) without the poses stamped from `before` (ns) on or
    after either's last: the recording stops with frames in it whose fused poses came after the stop,
    which a re-fusion makes."""
    end = min(max(k[1] for k in live), max(k[1] for k in again), before - 1)
    return ({k: v for k, v in live.items() if k[1] <= end}, {k: v for k, v in again.items() if k[1] <= end})


def reproducible_before(path, start):
    """The stamp (ns) from which on the fused poses of the summary bag at `path` cannot be made again
    exactly: rosbag stops recording one topic after another, so at the end the fusion's record of its
    ticks may name frames (stamped from `start` on) that the bag lacks, or the bag hold frames the
    record lacks. The earliest of those, and of every frame taken at the tick that took the first
    missing one or later (a pose fused at a tick is stamped no earlier than the frames it took)."""
    import rosbag
    from tycho_recorder.reprocess import read_ticks
    with rosbag.Bag(path) as bag:
        ticks, taken = read_ticks(bag)
        in_bag = {name: {msg.header.stamp.to_nsec() for _, msg, _ in
                         bag.read_messages(topics=[CORNERS % name])} for name in CAMERAS}
    first_tick, unrecorded = len(ticks), []
    for name in CAMERAS:
        took = taken.get(name, {})
        first_tick = min([first_tick] + [index for stamp, index in took.items() if stamp >= start and stamp not in in_bag[name]])
        unrecorded += [stamp for stamp in in_bag[name] if stamp >= start and stamp not in took]
    later = [stamp for took in taken.values() for stamp, index in took.items() if index >= first_tick]
    return min(later + unrecorded + [math.inf])


def first_frame(path):
    """The stamp (ns) of the last camera's first tracker frame in the bag at `path`."""
    import rosbag
    firsts = {}
    with rosbag.Bag(path) as bag:
        for topic, msg, _ in bag.read_messages(topics=[CORNERS % name for name in CAMERAS]):
            firsts.setdefault(topic, msg.header.stamp.to_nsec())
    return max(firsts.values())


def accuracy(path, truth, since=0.0):
    """({camera: p95 of its poses' position error, mm}, fused RMSE mm) of a summary bag, of the poses
    stamped from `since` (s) on; stale fused poses (a robot no camera saw for a while: a re-tracked
    camera may miss a tag for a few frames the live tracker found) left out by their covariance."""
    per_camera, fused = evaluation.bag_accuracy(path, truth, CAMERAS, since)
    return {name: value * 1e3 for name, value in per_camera.items()}, fused * 1e3


def installed(package):
    import rospkg
    try:
        return bool(rospkg.RosPack().get_path(package))
    except rospkg.ResourceNotFound:
        return False


def reprocessed(launch, bag, **args):
    """Runs reprocess.launch on `bag` to its end; its log."""
    process = launch.start('tycho_launchers', 'reprocess.launch', bag=bag, last_tag=ROBOTS - 1, **args)
    process.wait(300)
    return open(process.log_path).read()


@pytest.fixture(scope='module')
def wrong_calibration(calibration_dir, tmp_path_factory):
    """The simulated cameras' calibration with camera 1's position SHIFT off in x."""
    directory = str(tmp_path_factory.mktemp('wrong_calibration'))
    for name in os.listdir(calibration_dir):
        shutil.copy(os.path.join(calibration_dir, name), directory)
    path = os.path.join(directory, 'camera_1_transformer.yaml')
    with open(path) as stream:
        values = yaml.safe_load(stream)
    values['camera_pose']['position'][0] += SHIFT
    with open(path, 'w') as stream:
        yaml.safe_dump(values, stream)
    return directory


def record_experiment(ros, launch, calibration, directory, seconds):
    """Records an experiment of `seconds` simulated s with the simulated arena, the fusion and the
    recorder, the cameras calibrated by `calibration`; (summary bag, video bag, {tag: [ground
    truth]})."""
    from nav_msgs.msg import Odometry
    from std_srvs.srv import Trigger
    from tycho_msgs.msg import RecorderState
    truth = TopicRecorder(ros, {'/sim/epuck_%d/ground_truth' % j: Odometry for j in range(ROBOTS)})
    states = TopicRecorder(ros, {'/recorder/state': RecorderState})
    clock = SimClock(ros)
    process = launch.start('tycho_launchers', 'multi_camera.launch', camera='sim', fusion='builtin', robot_count=ROBOTS,
                           last_tag=ROBOTS - 1, calibration_dir=calibration, arena_origin=ORIGIN_ARG,
                           use_sim_time='true', real_time_factor=0.5, record='true', record_dir=directory,
                           min_free_gb=0)
    try:
        states.wait_until(lambda m: m['/recorder/state'] and m['/recorder/state'][-1].state == 'idle', 120,
                          'the recorder idle')
        wait_for_log(process.log_path, 'fusion: %d tags' % ROBOTS, 120)
        clock.wait_until(clock.now() + 3.0, timeout=120)       # every pipeline running
        ros.wait_for_service('/recorder/start', 30)
        assert ros.ServiceProxy('/recorder/start', Trigger)().success
        states.wait_until(lambda m: m['/recorder/state'][-1].state == 'recording', 60, 'recording')
        bags = states.get('/recorder/state')[-1].bags
        clock.sleep(seconds, timeout=20 * seconds)
        assert ros.ServiceProxy('/recorder/stop', Trigger)().success
        states.wait_until(lambda m: m['/recorder/state'][-1].state == 'idle', 60, 'the recording closed')
    finally:
        clock.stop()
        recorded = truth.stop()
        states.stop()
        stop_group(process)
    return bags[0], bags[1], {j: recorded['/sim/epuck_%d/ground_truth' % j] for j in range(ROBOTS)}


@pytest.fixture(scope='module')
def experiment(roscore, ros, ros_home, wrong_calibration, tmp_path_factory):
    """An experiment of 12 simulated s recorded with camera 1's calibration wrong."""
    launches = Launches(roscore, ros_home)
    try:
        return record_experiment(ros, launches, wrong_calibration, str(tmp_path_factory.mktemp('experiment')), 12.0)
    except Exception:
        for process, _ in launches.processes:
            print('--- end of %s\n%s' % (process.log_path, ''.join(open(process.log_path).readlines()[-40:])))
        raise
    finally:
        launches.stop_all()
        clear_parameters(ros)


def test_a_recording_fused_again_with_its_calibration_and_with_a_corrected_one(launch, calibration_dir,
                                                                             wrong_calibration, experiment):
    bag, _, truth = experiment
    recorded_cameras, recorded_fused, _ = bag_odometry(bag)

    # With the calibration in force (the bag's): the transformers' and the fusion's poses are the live
    # ones (each frame fused at the tick the fusion's record says took it).
    log = reprocessed(launch, bag)
    same = bag[:-len('.bag')] + '-reprocessed.bag'
    assert 'reprocess: wrote %s' % same in log, log[-3000:]
    cameras, fused, calibrations = bag_odometry(same)
    # rosbag subscribes to the topics one after another: a second from the recording's first frame on,
    # the bag has every camera's poses.
    start = first_frame(bag) + 1000000000
    for name in CAMERAS:
        live, again = keyed(recorded_cameras[name], start), keyed(cameras[name], start)
        common = set(live) & set(again)
        assert len(common) >= 0.99 * max(len(live), len(again)), name
        assert max(max(abs(a - b) for a, b in zip(live[k], again[k])) for k in common) < 1e-9, name
    every_live = keyed(recorded_fused, start)
    live, again = within_both(every_live, keyed(fused, start), reproducible_before(bag, start))
    common = sorted(set(live) & set(again))
    assert len(common) >= 0.99 * max(len(live), len(again))
    differences = np.array([math.hypot(live[k][0] - again[k][0], live[k][1] - again[k][1]) for k in common])
    print('re-fused with the calibration in force: %d of %d recorded poses (%d at the end left out), %.2f %% within '
          '0.1 mm, p99 %.3f mm, max %.3f mm' % (len(common), len(live), len(every_live) - len(live),
                                                100.0 * np.mean(differences <= 1e-4),
                                                np.percentile(differences, 99) * 1e3, differences.max() * 1e3))
    assert differences.max() <= 1e-4
    recorded_calibration = yaml.safe_load(calibrations['/camera_1/calibration'][0].yaml)
    assert recorded_calibration['camera_pose']['position'] == yaml.safe_load(
        open(os.path.join(wrong_calibration, 'camera_1_transformer.yaml')))['camera_pose']['position']

    # With the right calibration: camera 1 as accurate as the others, and the fused poses with it.
    log = reprocessed(launch, bag, calibration_dir=calibration_dir)
    corrected = bag[:-len('.bag')] + '-reprocessed-2.bag'          # the first is not written over
    assert 'reprocess: wrote %s' % corrected in log, log[-3000:]
    before, before_rmse = accuracy(bag, truth)
    after, after_rmse = accuracy(corrected, truth)
    print('p95 per camera (mm) recorded %s, fused RMSE %.2f mm; re-fused with the right calibration %s, %.2f mm'
          % (before, before_rmse, after, after_rmse))
    assert before['camera_1'] > 0.8 * SHIFT * 1e3 and before_rmse > 1.0
    assert after['camera_1'] < 1.0 and after['camera_1'] < 1.5 * max(after['camera_0'], after['camera_2'])
    assert after_rmse < 0.8          # a correctly calibrated run: 0.4–0.5 mm; camera 1 5 mm off: 2–9 mm
    _, _, calibrations = bag_odometry(corrected)
    assert calibrations['/camera_1/calibration'][0].path == os.path.join(calibration_dir, 'camera_1_transformer.yaml')


@pytest.mark.parametrize('fusion', ['builtin', 'robot_localization'])
def test_a_recording_fused_again_by_the_fusion_nodes_fed_by_a_play(launch, experiment, tmp_path, fusion):
    if fusion == 'robot_localization' and not installed('robot_localization'):
        pytest.skip('robot_localization is not installed here (Debian 12 does not package it)')
    bag, _, truth = experiment
    output = str(tmp_path / 'played.bag')
    log = reprocessed(launch, bag, fusion=fusion, replay='true', rate=2.0, output=output)
    assert 'at 2 × real time' in log and 'reprocess: wrote %s' % output in log, log[-3000:]
    _, recorded_fused, _ = bag_odometry(bag)
    _, fused, _ = bag_odometry(output)
    start = first_frame(bag) + 1000000000
    live, again = keyed(recorded_fused, start), keyed(fused, start)
    common = sorted(set(live) & set(again))
    differences = np.array([math.hypot(live[k][0] - again[k][0], live[k][1] - again[k][1]) for k in common])
    _, before_rmse = accuracy(bag, truth)
    _, rmse = accuracy(output, truth)
    print('%s fed by a play: %d of %d recorded poses at their stamps, differences median %.4f mm, p99 %.3f mm; '
          'fused RMSE %.2f mm (recorded %.2f mm)' % (fusion, len(common), len(live), np.median(differences) * 1e3,
                                                   np.percentile(differences, 99) * 1e3, rmse, before_rmse))
    # The same calibration (camera 1 off): about the same poses. Not to the bit: live, a loaded machine's
    # fusion takes a camera's frame that came more than max_wait late at a tick of its own, while the play
    # delivers each frame at the tick that took it, where it may join its stamp's other frames; with
    # camera 1 5 mm off that moves the fused RMSE by a fifth (1.56 → 1.89 mm on the CI machine). The right
    # calibration gives a tenth of it (0.15 mm).
    assert abs(rmse - before_rmse) < 0.5 * before_rmse
    if fusion == 'builtin':     # the node itself, on other ticks: a frame fused a tick earlier or later
        assert len(common) >= 0.97 * len(live) and np.median(differences) < 1e-5


def test_camera_2_tracked_again_from_the_video_bag(launch, calibration_dir, experiment, tmp_path):
    bag, video, truth = experiment
    output = str(tmp_path / 'retracked.bag')
    log = reprocessed(launch, bag, video_bag=video, calibration_dir=calibration_dir, output=output)
    assert 'camera_2: ' in log and 'frames tracked again from %s' % video in log and 'reprocess: wrote' in log, log[-3000:]
    recorded_cameras, _, _ = bag_odometry(bag)
    cameras, _, _ = bag_odometry(output)
    # The same images: the poses found again are the live tracker's (which read image_proc's grey
    # image; the video bag holds the colour one), within noise.
    import rosbag
    with rosbag.Bag(bag) as summary, rosbag.Bag(video) as images:      # the images of the summary's span
        span = summary.get_start_time(), summary.get_end_time()
        filmed = {m.header.stamp.to_nsec() for _, m, t in images.read_messages(topics=['/camera_2/camera/image_rect_color'])
                  if span[0] <= t.to_sec() <= span[1]}
    live = {k: v for k, v in keyed(recorded_cameras['camera_2'], first_frame(bag) + 1000000000).items() if k[1] in filmed}
    again = keyed(cameras['camera_2'])
    common = sorted(set(live) & set(again))
    differences = np.array([math.hypot(live[k][0] - again[k][0], live[k][1] - again[k][1]) for k in common])
    accuracy_now, fused_rmse = accuracy(output, truth, first_frame(bag) * 1e-9 + 1.0)
    print('camera 2 tracked again: %d of %d live poses of the filmed frames found again, difference median %.3f mm, '
          'p95 %.3f mm; p95 against the truth %.2f mm (live %.2f mm), fused RMSE %.2f mm'
          % (len(common), len(live), np.median(differences) * 1e3, np.percentile(differences, 95) * 1e3,
             accuracy_now['camera_2'], accuracy(bag, truth, first_frame(bag) * 1e-9 + 1.0)[0]['camera_2'], fused_rmse))
    assert len(common) >= 0.9 * len(live) and np.median(differences) < 1e-4
    assert accuracy_now['camera_2'] < 1.5 and fused_rmse < 0.8
    with rosbag.Bag(output) as new:
        assert new.get_message_count(CORNERS % 'camera_2') == len(filmed)


def test_a_bag_that_cannot_be_reprocessed_is_one_line(launch, tmp_path):
    log = reprocessed(launch, str(tmp_path / 'missing.bag'))
    assert 'reprocess: %s: no such bag' % (tmp_path / 'missing.bag') in log
    log = reprocessed(launch, str(tmp_path / 'missing.bag'), fusion='robot_localization')
    if installed('robot_localization'):
        assert 'reprocess: %s: no such bag' % (tmp_path / 'missing.bag') in log
    else:           # said before anything is read
        assert ('reprocess: fusion robot_localization: the package robot_localization is not installed' in log
                and 're-fuse with fusion:=builtin' in log), log[-3000:]
    log = reprocessed(launch, str(tmp_path / 'missing.bag'), fusion='ekf')
    assert "parameter fusion = 'ekf'" in log
    assert 'Traceback' not in log and not os.listdir(str(tmp_path))
