"""Broken and hostile input on every topic the nodes read: after a fuzz of each node (images,
positions, tag poses, calibrator input; over 10⁵ messages in all) every node still processes good
input, no fused pose moved beyond FUSED_TOLERANCE, no track of an ID only the fuzz sent is published
a forget_timeout later, and each node's log stays within its rate limit. Each input that once broke a
node (a width-0 image, future stamps, single ghost messages, odometry that is not a pose, a degenerate
calibration board, unnormalised stamps and random layout labels) is sent again exactly, and a
publisher that accepts connections and never answers stands next to the fused pipeline."""
import math
import os
import time

import numpy as np
import pytest
import yaml

from conftest import ORIGIN_ARG
from hostile import (DAY, UINT32_MAX, YEAR_2100, SilentPublisher, fuzz_corners, fuzz_image, fuzz_positions,
                     fuzz_positions_data,
                     fuzz_tag_poses)
from ros_helpers import (EXAMPLE_CALIBRATION, EXAMPLE_MESSAGE, cpu_seconds, image_message, log_lines, node_pid,
                         publish_until, wait_for, wait_for_log, wait_for_subscribers)
from tycho_common.probe import SimClock, TopicRecorder
from tycho_sim.evaluation import TruthTrack, fused_errors
from tycho_common import aruco
from tycho_common.positions import encode_positions
from tycho_common.board import board_tag_positions

pytestmark = pytest.mark.integration
HERE = os.path.dirname(os.path.abspath(__file__))
ROBOTS = 20
# What one node may log: ProblemLog's 20 lines and one summary per 10 s, plus its start-up lines.
LINES_PER_10_S = 21
START_UP_LINES = 40
# How far a fused pose may be from its robot while the pipeline is attacked: what the fusion holds to
# anyway (test_fusion.py). Every message the attack injects comes from a second publisher of a topic
# and is refused; one the attack makes the transformers publish would be refused by the fusion beyond
# jump_distance (5 cm).
FUSED_TOLERANCE = 0.05
FORGET_TIMEOUT = 10.0       # the fusion's default (s)
STALE_TIMEOUT = 1.0         # the fusion's default (s): a robot unheard of for longer is taken as lost
# The attack on the fused pipeline costs this 2-core machine about one core of its own (the test
# publishing 1500 messages a second, every node reading and refusing them): the arena runs at a
# quarter of real time, so that frames dropped for lack of CPU do not count as moves by the attack.
ATTACK_SPEED = 0.25


def log_bound(seconds, nodes):
    return nodes * (START_UP_LINES + int(math.ceil(seconds / 10.0) + 1) * LINES_PER_10_S)


def published_at(publisher, messages, rate):
    """Publishes `messages` (an iterable) at about `rate` a second; returns how many."""
    count, start = 0, time.time()
    for msg in messages:
        publisher.publish(msg)
        count += 1
        ahead = start + count / rate - time.time()
        if ahead > 0:
            time.sleep(ahead)                                     # the rate, on wall time
    return count


def marker_image_message(ros):
    grey = np.full((120, 160), 255, np.uint8)
    grey[20:100, 40:120] = aruco.marker_image(aruco.get_dictionary('DICT_4X4_50'), 23, 80)
    return image_message(ros, 'mono8', grey)


def test_tracker_survives_hostile_images_and_noise_cannot_take_the_machine(ros, launch, tmp_path):
    from sensor_msgs.msg import Image
    from std_msgs.msg import UInt32MultiArray
    (tmp_path / 'camera_0_transformer.yaml').write_text(EXAMPLE_CALIBRATION)
    process = launch.start(None, os.path.join(HERE, 'launch', 'one_camera.launch'), calibration_dir=str(tmp_path))
    recorder = TopicRecorder(ros, {'/camera_0/tracker/positions_stamped': UInt32MultiArray})
    images = ros.Publisher('/camera_0/camera/image_rect', Image, queue_size=10)
    wait_for_subscribers(images)
    recorder.wait_connected(30)
    started = time.time()

    def tracks_tag_23():
        recorder.clear()
        publish_until(images, lambda: marker_image_message(ros),
                      lambda: any(list(f.data[2:3]) == [23] for f in recorder.get('/camera_0/tracker/positions_stamped')),
                      20, 'the tracker to find tag 23')

    # Regression, exactly: this image once ended the tracker's processing thread for good.
    zero_width = Image(encoding='mono8', width=0, height=480, step=640, data=bytes(307200))
    zero_width.header.stamp = ros.Time.now()
    images.publish(zero_width)
    wait_for_log(process.log_path, 'width and height must be 1', 20)
    tracks_tag_23()

    # Fuzz: broken shapes, encodings and stamps, and full frames of noise.
    rng = np.random.default_rng(8)
    sent = 0
    for _ in range(500):
        msg = fuzz_image(rng, ros.get_time())
        images.publish(msg)
        sent += 1
        time.sleep(1 / 15.0 if msg.width == 1620 else 0.005)    # paces the fuzz (wall time): frames at 15 fps
    tracks_tag_23()

    # Noise only, at the camera rate: the tracker takes at most ~max_cpu_share (0.8) of one core, plus
    # what receiving 15 images a second costs; it processes what fits and drops the rest.
    pid = node_pid(ros, '/camera_0/tracker')
    recorder.clear()
    noise = fuzz_image(np.random.default_rng(1), ros.get_time(), noise_every=1)
    before, start = cpu_seconds(pid), time.time()
    for k in range(120):
        noise.header.stamp = ros.Time.now()
        images.publish(noise)
        time.sleep(max(0.0, start + (k + 1) / 15.0 - time.time()))   # a camera's 15 fps, on wall time
    share = (cpu_seconds(pid) - before) / (time.time() - start)
    processed = len(recorder.get('/camera_0/tracker/positions_stamped'))
    print('noise frames at 15 fps: tracker CPU %.0f %% of one core, %d of 120 processed' % (share * 100, processed))
    assert share < 0.95 and 0 < processed < 120
    tracks_tag_23()

    assert process.poll() is None
    lines = log_lines(process.log_path)
    assert sum('width and height must be 1' in line for line in lines) >= 1
    assert not [line for line in lines if 'Traceback' in line or 'unexpected error' in line]
    assert len(lines) <= log_bound(time.time() - started, 2), '%d log lines' % len(lines)
    print('tracker: %d hostile images, %d log lines' % (sent + 120, len(lines)))


def test_transformer_survives_fuzzed_positions(ros, launch, tmp_path):
    from geometry_msgs.msg import PolygonStamped
    from nav_msgs.msg import Odometry
    from std_msgs.msg import MultiArrayDimension, MultiArrayLayout, UInt32MultiArray
    from tycho_common.geometry import inside_convex
    from tycho_msgs.msg import TagPoses
    (tmp_path / 'camera_0_transformer.yaml').write_text(EXAMPLE_CALIBRATION)
    process = launch.start(None, os.path.join(HERE, 'launch', 'one_camera.launch'), calibration_dir=str(tmp_path))
    topics = {'/camera_0/epuck_%d/odom' % j: Odometry for j in range(50)}
    topics.update({'/camera_0/tag_poses': TagPoses, '/camera_0/view': PolygonStamped})
    recorder = TopicRecorder(ros, topics)
    positions = ros.Publisher('/camera_0/tracker/positions_stamped', UInt32MultiArray, queue_size=1000)
    wait_for_subscribers(positions)
    recorder.wait_connected(30)
    recorder.wait_until(lambda m: m['/camera_0/view'], 20, 'the transformer\'s view')
    started = time.time()

    # Regression, exactly: a stamp of (2³² − 1, 2³² − 1) made every publish fail with a 100-line
    # traceback; layouts with random labels each got a line of their own.
    exact = [UInt32MultiArray(data=[UINT32_MAX, UINT32_MAX] + EXAMPLE_MESSAGE) for _ in range(200)]
    rng = np.random.default_rng(6)
    exact += [UInt32MultiArray(layout=MultiArrayLayout(dim=[MultiArrayDimension(label='%x' % rng.integers(2 ** 60),
                                                                                size=1, stride=9)]),
                               data=[int(ros.get_time()), 0] + EXAMPLE_MESSAGE) for _ in range(2000)]
    sent = published_at(positions, exact, 3000)
    sent += published_at(positions, (fuzz_positions(rng, ros.get_time()) for _ in range(40000)), 3000)
    fuzz_end = ros.get_time()

    # A good message after the fuzz: once its frame is out, so is every frame before it (one connection).
    good = ros.Time.now()
    positions.publish(UInt32MultiArray(data=[good.secs, good.nsecs] + EXAMPLE_MESSAGE))
    recorder.wait_until(lambda m: any(f.header.stamp == good for f in m['/camera_0/tag_poses']) and
                        any(o.header.stamp == good for o in m['/camera_0/epuck_7/odom']), 20,
                        'the transformer to process a good message after the fuzz')
    during = recorder.snapshot()
    odom = [o for o in recorder.get('/camera_0/epuck_7/odom') if o.header.stamp == good][0]
    assert (odom.pose.pose.position.x, odom.pose.pose.position.y) == pytest.approx((-0.039203, 0.004938), abs=1e-6)

    # What the fuzz got through is plausible: finite, inside the camera's view, stamped near the clock.
    view = [(p.x, p.y) for p in during['/camera_0/view'][-1].polygon.points]
    fuzzed = [f for f in during['/camera_0/tag_poses'] if f.header.stamp != good]
    poses = [(f.header.stamp.to_sec(), tag) for f in fuzzed for tag in f.tags]
    assert poses, 'no fuzzed marker was plausible enough to pass: the fuzz misses a case'
    xy = np.array([(tag.x, tag.y) for _, tag in poses])
    assert inside_convex(xy, view, 1e-6).all()
    assert all(math.isfinite(tag.yaw) for _, tag in poses)
    assert all(started - 5.5 <= stamp <= fuzz_end + 0.5 for stamp, _ in poses)
    assert all(len(f.tags) <= 12 for f in fuzzed)

    assert process.poll() is None
    lines = [line for line in log_lines(process.log_path) if 'transformer' in line or 'Traceback' in line]
    assert not [line for line in lines if 'Traceback' in line or 'unexpected error' in line]
    assert len(lines) <= log_bound(time.time() - started, 1), '%d log lines' % len(lines)
    print('transformer: %d hostile messages, %d plausible poses passed, %d log lines' % (sent, len(poses), len(lines)))


CALIBRATION = {'x_offset': -800.0, 'y_offset': 600.0, 'angular_offset': 0.1, 'scale_factor': 0.002}


def board_data(secs, calibration=CALIBRATION, half=0.02):
    """positions_stamped data of the calibration board seen by a camera of `calibration`."""
    c, s = math.cos(calibration['angular_offset']), math.sin(calibration['angular_offset'])
    ids, corners = [], []
    for tag_id, (x, y) in board_tag_positions().items():
        tag = []
        for dx, dy in ((-half, half), (half, half), (half, -half), (-half, -half)):
            ax, ay = x + dx, y + dy     # inverse of the transformer's formula
            u = -(calibration['x_offset'] + (c * ax - s * ay) / calibration['scale_factor'])
            tag.append([u, calibration['y_offset'] + (s * ax + c * ay) / calibration['scale_factor']])
        ids.append(tag_id)
        corners.append(tag)
    return encode_positions(secs, 0, ids, np.array(corners))


def test_calibrator_never_writes_a_bad_calibration(ros, launch, tmp_path):
    from std_msgs.msg import Bool, UInt32MultiArray
    output = tmp_path / 'camera_0_transformer.yaml'
    previous = '# a good calibration made earlier\n' + yaml.safe_dump(dict(CALIBRATION, x_offset=-801.0))
    output.write_text(previous)
    process = launch.start(None, os.path.join(HERE, 'launch', 'calibrator.launch'), output_file=str(output))
    alive = TopicRecorder(ros, {'/camera_0/alive': Bool})
    positions = ros.Publisher('/camera_0/tracker/positions_stamped', UInt32MultiArray, queue_size=1000)
    wait_for_subscribers(positions)
    started = time.time()

    # Regression, exactly: the nine board tags with every corner at pixel 0 were calibrated into
    # scale_factor .inf with a NaN residual, and overwrote the good file. Also: nine proper markers
    # all at one place (the fit's scale is infinite), and a mirrored board.
    secs = int(ros.get_time())
    collapsed = np.array(board_data(secs)[2:]).reshape(9, 9)
    collapsed[:, 1:] = [810, 590, 830, 591, 830, 611, 809, 610]
    mirrored = np.array(board_data(secs)[2:]).reshape(9, 9)
    mirrored[:, 1::2] = 1620 - mirrored[:, 1::2]
    mirrored[:, 1:] = mirrored[:, [1, 2, 7, 8, 5, 6, 3, 4]]   # keep each marker turning clockwise
    bad = [[secs, 0] + [v for tag in board_data(secs)[2::9] for v in [tag] + [0] * 8]] * 40
    bad += [[secs, 0] + collapsed.reshape(-1).tolist()] * 40 + [[secs, 0] + mirrored.reshape(-1).tolist()] * 40
    sent = published_at(positions, (UInt32MultiArray(data=d) for d in bad), 500)
    # Fuzz, with frames holding the nine board IDs at random places among them.
    rng = np.random.default_rng(5)

    def fuzz(k):
        data = fuzz_positions_data(rng, ros.get_time())
        if k % 4 == 0 and len(data) >= 2 + 9 * 9:
            data[2:2 + 81:9] = board_data(0)[2::9]
        return UInt32MultiArray(data=data)
    sent += published_at(positions, (fuzz(k) for k in range(20000)), 3000)
    # (Had any of it been taken for the board, the file written from the good frames below would be off.)
    assert process.poll() is None and output.read_text() == previous
    assert alive.get('/camera_0/alive')[-1].data is True

    # Good frames of the board: calibrated, written, done.
    sent += published_at(positions, (UInt32MultiArray(data=board_data(int(ros.get_time()))) for _ in range(10)), 15)
    wait_for(lambda: output.read_text() != previous, 30, 'the calibration file')
    fitted = yaml.safe_load(output.read_text())
    assert fitted['x_offset'] == pytest.approx(-800.0, abs=0.5) and fitted['y_offset'] == pytest.approx(600.0, abs=0.5)
    assert fitted['angular_offset'] == pytest.approx(0.1, abs=0.005)
    assert fitted['scale_factor'] == pytest.approx(0.002, rel=0.005)
    lines = log_lines(process.log_path)
    assert not [line for line in lines if 'Traceback' in line or 'unexpected error' in line]
    assert len(lines) <= log_bound(time.time() - started, 1), '%d log lines' % len(lines)
    print('calibrator: %d hostile messages, %d log lines' % (sent, len(lines)))


ROBOT_CENTRES = [(-0.8, -0.5), (0.0, -0.5), (0.8, -0.5), (-0.4, 0.5), (0.4, 0.5)]
FUZZ_TOLERANCE = 0.06   # m; see test_fusion_survives_fuzzed_frames


def circling(j, t):
    """Pose (x, y, yaw) at time t of test robot j: 0.1 m/s on a 0.3 m circle."""
    angle = t / 3.0 + j
    cx, cy = ROBOT_CENTRES[j]
    return cx + 0.3 * math.cos(angle), cy + 0.3 * math.sin(angle), angle + math.pi / 2


def test_fusion_survives_fuzzed_frames(ros, launch):
    """The fusion's own checks, with fuzz from the cameras' own publisher (the test): the frames of
    five robots at 15 fps per camera, mixed with 40 000 fuzzed frames. A fuzzed pose that lands
    within jump_distance + max_speed × max_stamp_future (5 + 2 cm) of a robot, with a plausible stamp,
    cannot be told from a measurement and is fused: FUZZ_TOLERANCE."""
    from geometry_msgs.msg import PolygonStamped
    from nav_msgs.msg import Odometry
    from tycho_common.odometry import tag_poses_message, view_message
    from tycho_msgs.msg import TagPose, TagPoses
    recorder = TopicRecorder(ros, {'/epuck_%d/odometry/filtered' % j: Odometry for j in range(50)})
    process = launch.start(None, os.path.join(HERE, 'launch', 'fusion.launch'))
    frames = [ros.Publisher('/camera_%d/tag_poses' % i, TagPoses, queue_size=2000) for i in range(3)]
    views = [ros.Publisher('/camera_%d/view' % i, PolygonStamped, queue_size=1, latch=True) for i in range(3)]
    for view in views:
        view.publish(view_message(ros.Time(), 'odom', ((-1.5, -1.5), (1.5, -1.5), (1.5, 1.5), (-1.5, 1.5))))
    for publisher in frames:
        wait_for_subscribers(publisher)
    covariance = [1e-6, 0, 0, 0, 1e-6, 0, 0, 0, 1e-6]
    rng = np.random.default_rng(9)

    real_stamps = []     # of the robots' frames sent: this process may not keep up 15 fps on a slow machine

    def real_frames(t):
        real_stamps.append(t)
        stamp = ros.Time.from_sec(t)
        for i in range(3):
            poses = [(j,) + tuple(np.add(circling(j, t), rng.normal(0, 5e-4, 3))) for j in range(len(ROBOT_CENTRES))]
            frames[i].publish(tag_poses_message(stamp, 'odom', poses, covariance))

    def run(seconds, fuzz_per_frame, exact=()):
        sent, start, k = 0, time.time(), 0
        while time.time() < start + seconds:
            real_frames(time.time())
            for msg in exact if k == 0 else ():
                frames[sent % 3].publish(msg)
                sent += 1
            for _ in range(fuzz_per_frame):
                frames[int(rng.integers(0, 3))].publish(fuzz_tag_poses(rng, time.time()))
                sent += 1
            k += 1
            time.sleep(max(0.0, start + k / 15.0 - time.time()))   # the cameras' 15 fps, on wall time
        return sent

    run(3.0, 0)
    recorder.wait_until(lambda m: all(m['/epuck_%d/odometry/filtered' % j] for j in range(5)), 20, 'fused output')
    attack_start = time.time()
    now = ros.Time.now()
    exact = []
    for stamp in (now + ros.Duration(DAY), ros.Time(YEAR_2100), raw_stamp(ros, now.secs, UINT32_MAX)):
        exact.append(tag_poses_message(stamp, 'odom', [(0, 0.5, 0.5, 0.0)], covariance))     # far future
    exact += [tag_poses_message(now, 'odom', [(j, 0.02 * j - 0.5, 0.3, 0.0)], covariance)  # lone ghosts
              for j in range(5, 50)]
    for frame_id, tag in (('odom', TagPose(1, 0.0, -0.5, float('nan'), covariance)),          # not a pose
                          ('odom', TagPose(2, 0.8, -0.2, 0.0, [-1e-6, 0, 0, 0, -1e-6, 0, 0, 0, -1e-6])),
                          ('map', TagPose(3, -0.4, 0.2, 0.0, covariance))):
        bad = TagPoses()
        bad.header.stamp, bad.header.frame_id, bad.tags = now, frame_id, [tag]
        exact.append(bad)
    sent = run(30.0, 90, exact)
    attack_end = time.time()
    run(FORGET_TIMEOUT + 2.0, 0)
    recorded = recorder.stop()

    worst = 0.0
    for j in range(5):
        messages = [m for m in recorded['/epuck_%d/odometry/filtered' % j] if m.header.stamp.to_sec() > attack_start]
        errors = [math.hypot(m.pose.pose.position.x - circling(j, m.header.stamp.to_sec())[0],
                             m.pose.pose.position.y - circling(j, m.header.stamp.to_sec())[1]) for m in messages]
        worst = max(worst, max(errors))
        assert max(errors) <= FUZZ_TOLERANCE, 'robot %d moved %.3f m by the fuzz' % (j, max(errors))
        assert all(math.isfinite(v) for m in messages for v in [m.pose.pose.orientation.z] + list(m.pose.covariance))
        stamps = [m.header.stamp.to_sec() for m in messages]
        # Never silenced: the fusion answers each of the robots' frames this process managed to send
        # between its 1 400 fuzzed ones a second (15 fps, or fewer on a slow machine), and no robot goes
        # quiet for as long as a consumer takes it for lost (unless this process itself stalled longer).
        during = [t for t in stamps if attack_start + 1 <= t < attack_end - 1]
        frames_sent = [t for t in real_stamps if attack_start + 1 <= t < attack_end - 1]
        print('robot %d: %d outputs for %d frames sent during the attack (%.1f a second)'
              % (j, len(during), len(frames_sent), len(during) / (attack_end - attack_start - 2)))
        assert len(during) >= 0.8 * len(frames_sent), 'robot %d: %d outputs for %d frames' % (
            j, len(during), len(frames_sent))
        silent, unsent = max(np.diff(during)), max(np.diff(frames_sent))
        assert silent < max(STALE_TIMEOUT, unsent + 0.2), 'robot %d silent for %.2f s (frames sent at most %.2f s ' \
            'apart)' % (j, silent, unsent)
    late = [j for j in range(5, 50) if any(m.header.stamp.to_sec() > attack_end + FORGET_TIMEOUT + 0.5
                                           for m in recorded['/epuck_%d/odometry/filtered' % j])]
    assert not late, 'IDs sent only by the fuzz still published: %s' % late
    ghosts = sum(1 for j in range(5, 50) if recorded['/epuck_%d/odometry/filtered' % j])
    lines = log_lines(process.log_path)
    assert not [line for line in lines if 'Traceback' in line or 'unexpected error' in line]
    assert len(lines) <= log_bound(time.time() - attack_start, 1), '%d log lines' % len(lines)
    print('fusion: %d fuzzed frames; worst error of a robot %.1f mm; %d IDs sent only by the fuzz were published '
          'for a while, none %g s later; %d log lines' % (sent, worst * 1e3, ghosts, FORGET_TIMEOUT, len(lines)))


def odometry(ros, stamp, x, y, qz, qw, covariance=1e-6, frame='odom'):
    from nav_msgs.msg import Odometry
    msg = Odometry()
    msg.header.stamp, msg.header.frame_id = stamp, frame
    msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
    msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = qz, qw
    msg.pose.covariance = [covariance if i in (0, 7, 35) else 0.0 for i in range(36)]
    return msg


def raw_stamp(ros, secs, nsecs):
    """A Time holding exactly these fields (rospy's constructor would carry nanoseconds into seconds)."""
    stamp = ros.Time()
    stamp.secs, stamp.nsecs = secs, nsecs
    return stamp


def test_fused_pipeline_under_attack(ros, launch, calibration_dir):
    from nav_msgs.msg import Odometry
    from tycho_common.odometry import tag_poses_message
    from tycho_msgs.msg import MarkerCorners, TagPose, TagPoses
    import rosgraph
    silent = SilentPublisher(rosgraph.get_master_uri(), ['/camera_%d/tag_poses' % i for i in range(3)],
                             'tycho_msgs/TagPoses')
    topics = {'/sim/epuck_%d/ground_truth' % j: Odometry for j in range(ROBOTS)}
    topics.update({'/epuck_%d/odometry/filtered' % j: Odometry for j in range(50)})
    recorder = TopicRecorder(ros, topics)
    frames = TopicRecorder(ros, {'/camera_%d/tag_poses' % i: TagPoses for i in range(3)})
    clock = SimClock(ros)
    process = launch.start('tycho_launchers', 'multi_camera.launch', camera='sim', fusion='builtin',
                           robot_count=ROBOTS, calibration_dir=calibration_dir, arena_origin=ORIGIN_ARG, seed=31,
                           use_sim_time='true', real_time_factor=ATTACK_SPEED)
    try:
        recorder.wait_until(lambda m: all(m['/epuck_%d/odometry/filtered' % j] for j in range(ROBOTS)), 120,
                            'fused output for every robot')
        # The publisher that never answers has been there from the start: the fusion answers every frame
        # of the transformers, one output per image time of each tag. (How many frames the transformers
        # deliver is the machine's business: a busy one drops some before they get here.)
        t0 = clock.now()
        clock.sleep(8.0, timeout=8.0 / ATTACK_SPEED * 4)
        window = (t0 + 1.0, t0 + 7.0)
        delivered = [msg for messages in frames.stop().values() for msg in messages]   # not the attack's own
        counts = []
        for j in range(ROBOTS):
            measured = {round(msg.header.stamp.to_sec(), 3) for msg in delivered
                        if window[0] <= msg.header.stamp.to_sec() < window[1] and any(t.id == j for t in msg.tags)}
            published = {round(m.header.stamp.to_sec(), 3) for m in recorder.get('/epuck_%d/odometry/filtered' % j)}
            assert len(measured) >= 3 * (window[1] - window[0]), 'tag %d in %d frames' % (j, len(measured))
            unanswered = measured - published
            counts.append(len(measured))
            assert len(unanswered) <= 0.05 * len(measured), (
                'tag %d: %d of its %d image times not published next to a silent publisher'
                % (j, len(unanswered), len(measured)))
        print('next to a silent publisher: tags in %d to %d frames of the %d s' % (
            min(counts), max(counts), window[1] - window[0]))

        pubs = {i: ros.Publisher('/camera_%d/tag_poses' % i, TagPoses, queue_size=1000) for i in range(3)}
        odoms = {(i, j): ros.Publisher('/camera_%d/epuck_%d/odom' % (i, j), Odometry, queue_size=100)
                 for i in range(3) for j in (5, 6, 7, 8, 45)}
        trackers = {i: ros.Publisher('/camera_%d/tracker/marker_corners' % i, MarkerCorners, queue_size=1000)
                    for i in range(3)}
        for publisher in list(pubs.values()) + list(trackers.values()):   # nobody reads the odom topics now
            wait_for_subscribers(publisher)
        attack_start, wall_start = clock.now(), time.time()
        log_start = len(log_lines(process.log_path))
        now = ros.Time.from_sec(clock.now())
        pose = (0.1, 0.1, 0.0)
        sent = 0
        # Regression, exactly (on the odometry topics the fusion used to read, and on its inputs now):
        # robot 5 stamped a day ahead, in 2100, and with nanoseconds 2³² − 1.
        for stamp in (now + ros.Duration(DAY), ros.Time(YEAR_2100), raw_stamp(ros, now.secs, UINT32_MAX)):
            for i in range(3):
                odoms[(i, 5)].publish(odometry(ros, stamp, 0.1, 0.1, 0.0, 1.0))
                pubs[i].publish(tag_poses_message(stamp, 'odom', [(5,) + pose], [1e-6, 0, 0, 0, 1e-6, 0, 0, 0, 1e-6]))
                sent += 2
        # Regression: a single plausible message for each unused ID; far poses of real robots.
        for j in range(ROBOTS, 50):
            pubs[j % 3].publish(tag_poses_message(now, 'odom', [(j, 0.02 * j - 0.5, 0.3, 0.0)], [1e-6, 0, 0, 0, 1e-6,
                                                                                               0, 0, 0, 1e-6]))
            odoms[(j % 3, 45)].publish(odometry(ros, now, 0.2, 0.2, 0.0, 1.0))
            sent += 2
        # Regression: odometry that is not a pose (NaN or zero quaternion, negative covariance, wrong
        # frame), and the same faults in tag poses.
        for k in range(100):
            stamp = ros.Time.from_sec(clock.now())
            for i in range(3):
                for j, msg in zip((6, 7, 8, 8), (odometry(ros, stamp, 0, 0, float('nan'), float('nan')),
                                                 odometry(ros, stamp, 0, 0, 0.0, 0.0),
                                                 odometry(ros, stamp, 0, 0, 0.0, 1.0, covariance=-1e-6),
                                                 odometry(ros, stamp, 0, 0, 0.0, 1.0, frame='map'))):
                    odoms[(i, j)].publish(msg)
                bad = TagPoses()
                bad.header.stamp, bad.header.frame_id = stamp, 'odom' if k % 2 else 'map'
                bad.tags = [TagPose(6, 0.0, 0.0, float('nan'), [1e-6, 0, 0, 0, 1e-6, 0, 0, 0, 1e-6]),
                            TagPose(7, 0.0, 0.0, 0.0, [-1e-6, 0, 0, 0, -1e-6, 0, 0, 0, -1e-6])]
                pubs[i].publish(bad)
                sent += 5
            time.sleep(0.01)                                        # paces the attack (wall time)
        # Fuzz on every fusion input and every transformer input.
        rng = np.random.default_rng(4)
        for k in range(40000):
            if k % 3 == 0:
                trackers[k // 3 % 3].publish(fuzz_corners(rng, clock.now()))
            else:
                pubs[k % 3].publish(fuzz_tag_poses(rng, clock.now()))
            sent += 1
            if k % 100 == 99:
                time.sleep(max(0.0, wall_start + k / 1500.0 - time.time()))   # 1 500 a second, on wall time
        attack_end = clock.now()
        clock.wait_until(attack_end + FORGET_TIMEOUT + 2.0, timeout=(FORGET_TIMEOUT + 2.0) / ATTACK_SPEED * 4)
        end = clock.now()
        recorded = recorder.snapshot()
        wall_seconds = time.time() - wall_start
    finally:
        silent.close()
        clock.stop()

    tracks = {j: TruthTrack(recorded['/sim/epuck_%d/ground_truth' % j]) for j in range(ROBOTS)}
    worst = 0.0
    for j in range(ROBOTS):
        messages = [m for m in recorded['/epuck_%d/odometry/filtered' % j] if m.header.stamp.to_sec() > attack_start]
        for m in messages:
            values = [m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.orientation.z,
                      m.pose.pose.orientation.w] + list(m.pose.covariance)
            assert all(map(math.isfinite, values)), 'NaN in tag %d output' % j
        errors = fused_errors(messages, tracks[j])
        assert errors, j
        worst = max(worst, max(e[1] for e in errors))
        assert max(e[1] for e in errors) <= FUSED_TOLERANCE, 'tag %d moved %.3f m by the attack' % (
            j, max(e[1] for e in errors))
        last = [m.header.stamp.to_sec() for m in messages if m.header.stamp.to_sec() > end - 3.0]
        assert len(last) >= 13 * 2, 'tag %d: %d outputs in the last 2 s' % (j, len(last))
    for j in range(ROBOTS, 50):
        late = [m for m in recorded['/epuck_%d/odometry/filtered' % j]
                if m.header.stamp.to_sec() > attack_end + FORGET_TIMEOUT + 0.5]
        assert not late, 'tag %d, sent only by the attack, still published' % j
    ghosts = sum(1 for j in range(ROBOTS, 50) if recorded['/epuck_%d/odometry/filtered' % j])
    lines = log_lines(process.log_path, log_start)
    assert not [line for line in lines if 'Traceback' in line or 'unexpected error' in line]
    # Eight nodes read the attacked topics: the three trackers and transformers, the fusion, the
    # consistency monitor.
    assert len(lines) <= log_bound(wall_seconds, 8), '%d log lines' % len(lines)
    print('fused pipeline: %d hostile messages; worst error of a robot %.1f mm; %d IDs sent only by the attack '
          'were published for a while, none %g s later; %d log lines' % (sent, worst * 1e3, ghosts, FORGET_TIMEOUT,
                                                                       len(lines)))
