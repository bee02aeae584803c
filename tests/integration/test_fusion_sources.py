"""Who may feed the built-in fusion, and what one message may cost it: a publisher that lies about
its caller id, one that sends once and stays connected and silent, a stray publisher that is a
camera's only one, a frame of 10 000 poses; and simulated time that goes back (two `rosbag play
--clock` runs in a row). The test plays the transformers: three robots circling, seen by the three
cameras at 15 fps (camera 2 absolute, cameras 0 and 1 differential, as in ukf_tycho.yaml)."""
import math
import os
import re
import subprocess
import threading
import time

import numpy as np
import pytest

from hostile import ScriptedPublisher, serialised
from ros_helpers import cpu_seconds, log_lines, node_pid, wait_for, wait_for_log, wait_for_subscribers
from tycho_common.probe import TopicRecorder

pytestmark = pytest.mark.integration
HERE = os.path.dirname(os.path.abspath(__file__))
ROBOTS = 3
RATE = 15.0                 # camera frames a second
TOLERANCE = 0.01            # m a fused pose may be from its robot under these attacks (noise: 0.5 mm)
IDLE_SWITCH = 2.0           # s: tycho_common.checks.IDLE_SWITCH
COVARIANCE = [1e-6, 0, 0, 0, 1e-6, 0, 0, 0, 1e-6]


def circling(j, t):
    """Pose (x, y, yaw) of robot j at time t: 0.1 m/s on a 0.3 m circle."""
    angle = t / 3.0 + 2.0 * j
    return 0.8 * j - 0.8 + 0.3 * math.cos(angle), 0.3 * math.sin(angle), angle + math.pi / 2


def arena_view(ros, stamp=None):
    from tycho_common.odometry import view_message
    return view_message(stamp or ros.Time(), 'odom', ((-2.0, -1.5), (2.0, -1.5), (2.0, 1.5), (-2.0, 1.5)))


def frame_message(ros, t, robots, rng, offset=(0.0, 0.0)):
    from tycho_common.odometry import tag_poses_message
    poses = []
    for j in robots:
        x, y, yaw = np.add(circling(j, t), rng.normal(0, 5e-4, 3))
        poses.append((j, x + offset[0], y + offset[1], yaw))
    return tag_poses_message(ros.Time.from_sec(t), 'odom', poses, COVARIANCE)


class Cameras(object):
    """The three transformers, played by the test: frames of `robots[i]` from camera i at 15 fps on
    the wall clock, in a thread, until stop()."""

    def __init__(self, ros, robots):
        from geometry_msgs.msg import PolygonStamped
        from tycho_msgs.msg import TagPoses
        self.ros, self.robots = ros, dict(robots)
        self.publishers = {i: ros.Publisher('/camera_%d/tag_poses' % i, TagPoses, queue_size=20) for i in range(3)}
        self.views = [ros.Publisher('/camera_%d/view' % i, PolygonStamped, queue_size=1, latch=True) for i in range(3)]
        for view in self.views:
            view.publish(arena_view(ros))
        for publisher in self.publishers.values():
            wait_for_subscribers(publisher)
        self.rng = np.random.default_rng(3)
        self.lock = threading.Lock()
        self.running = True
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        period, next_time = 1.0 / RATE, time.time()
        while self.running:
            with self.lock:
                for i, robots in self.robots.items():
                    self.publishers[i].publish(frame_message(self.ros, time.time(), robots, self.rng))
            next_time += period
            time.sleep(max(0.0, next_time - time.time()))   # a camera's pace, on wall time

    def stop_camera(self, i):
        """Camera i's transformer is gone: its publisher unregistered."""
        with self.lock:
            del self.robots[i]
            self.publishers.pop(i).unregister()

    def restart_camera(self, i, robots):
        """Camera i's transformer started again: a new publisher, the same node name."""
        from tycho_msgs.msg import TagPoses
        publisher = self.ros.Publisher('/camera_%d/tag_poses' % i, TagPoses, queue_size=20)
        with self.lock:
            self.publishers[i], self.robots[i] = publisher, robots

    def send(self, i, msg):
        with self.lock:
            self.publishers[i].publish(msg)

    def stop(self):
        self.running = False
        self.thread.join()


def fused_recorder(ros, ids=range(50)):
    from nav_msgs.msg import Odometry
    return TopicRecorder(ros, {'/epuck_%d/odometry/filtered' % j: Odometry for j in ids})


def fused_error(msg, j):
    x, y, _ = circling(j, msg.header.stamp.to_sec())
    return math.hypot(msg.pose.pose.position.x - x, msg.pose.pose.position.y - y)


def start_fusion(ros, launch, robots=None):
    recorder = fused_recorder(ros)
    process = launch.start(None, os.path.join(HERE, 'launch', 'fusion.launch'))
    cameras = Cameras(ros, robots or {i: list(range(ROBOTS)) for i in range(3)})
    recorder.wait_until(lambda m: all(m['/epuck_%d/odometry/filtered' % j] for j in range(ROBOTS)), 30,
                        'fused output of every robot')
    return recorder, process, cameras


def scripted_frames(ros, robots, offset, seconds, ids_offset=0):
    """Serialised frames of `robots` (ids + ids_offset) `offset` m from them, 15 a second for `seconds`."""
    rng = np.random.default_rng(5)

    def frames():
        end = time.time() + seconds
        while time.time() < end:
            msg = frame_message(ros, time.time(), robots, rng, offset)
            for tag in msg.tags:
                tag.id += ids_offset
            yield serialised(msg)
    return frames


def run_intruder(process, intruder, says, timeout):
    """Until the fusion's log `says` it noticed `intruder` (a ScriptedPublisher) and it sent all it
    had; then it is gone."""
    try:
        intruder.wait_sending()
        wait_for_log(process.log_path, says, 20)
        wait_for(lambda: not intruder.thread_alive(), timeout, 'the intruder to finish')
    finally:
        intruder.close()


def test_a_forged_caller_id_is_refused_and_moves_nothing(ros, launch):
    import rosgraph
    from tycho_msgs.msg import TagPoses
    recorder, process, cameras = start_fusion(ros, launch)
    try:
        recorder.clear()
        # Registered as /intruder, its connection header claiming the test's own name (the camera's
        # transformer): robot 0 a metre off, and five IDs no robot has.
        intruder = ScriptedPublisher(rosgraph.get_master_uri(), '/camera_2/tag_poses', TagPoses._type, TagPoses._md5sum,
                                     scripted_frames(ros, [0, 1, 2, 3, 4], (1.0, 0.0), 6.0, ids_offset=10),
                                     caller_id='/intruder', interval=1.0 / RATE, claims=ros.get_name())
        run_intruder(process, intruder, 'gives a false caller id', 20)
        recorded = recorder.snapshot()
    finally:
        cameras.stop()
    for j in range(ROBOTS):
        messages = recorded['/epuck_%d/odometry/filtered' % j]
        assert len(messages) > 5 * RATE, j
        assert max(fused_error(m, j) for m in messages) < TOLERANCE, j
        stamps = [m.header.stamp.to_sec() for m in messages]
        assert max(np.diff(stamps)) < 0.5, 'fused output of robot %d stalled' % j
    assert not any(recorded['/epuck_%d/odometry/filtered' % j] for j in range(10, 15)), 'a ghost was published'
    log = '\n'.join(log_lines(process.log_path))
    assert 'calling itself %s while the first one sends' % ros.get_name() in log and '/intruder' in log


def test_a_silent_publisher_does_not_lock_out_a_restarted_transformer(ros, launch):
    import rosgraph
    from tycho_msgs.msg import TagPoses
    recorder, process, cameras = start_fusion(ros, launch)
    try:
        cameras.stop_camera(2)
        # A stray publisher sends camera 2 one good frame, then stays connected and silent.
        rng = np.random.default_rng(7)
        stray = ScriptedPublisher(rosgraph.get_master_uri(), '/camera_2/tag_poses', TagPoses._type, TagPoses._md5sum,
                                  lambda: [serialised(frame_message(ros, time.time(), [0], rng))], caller_id='/stray')
        stray.wait_sending()
        wait_for_log(process.log_path, 'now taking /camera_2/tag_poses from /stray', 20)
        # Camera 2's transformer comes back, now also seeing robot 3 (which no other camera sees).
        back = time.time()
        cameras.restart_camera(2, list(range(ROBOTS)) + [3])
        recorder.wait_until(lambda m: m['/epuck_3/odometry/filtered'], IDLE_SWITCH + 10, 'the restarted camera 2')
        taken = time.time() - back
        stray.close()
    finally:
        cameras.stop()
    print('restarted transformer taken %.2f s after it came back (a silent publisher held the topic)' % taken)
    assert taken < IDLE_SWITCH + 3.0
    wait_for_log(process.log_path, '(nothing usable from /stray for 2 s)', 10)


def test_a_stray_publisher_alone_cannot_move_a_robot(ros, launch):
    import rosgraph
    from tycho_msgs.msg import TagPoses
    recorder, process, cameras = start_fusion(ros, launch)
    try:
        # Camera 2's transformer is killed; a stray publisher is that topic's only one, with robot 0
        # consistently a metre off. Cameras 0 and 1 still see robot 0 where it is.
        cameras.stop_camera(2)
        recorder.clear()
        stray = ScriptedPublisher(rosgraph.get_master_uri(), '/camera_2/tag_poses', TagPoses._type, TagPoses._md5sum,
                                  scripted_frames(ros, [0], (1.0, 0.0), 8.0), caller_id='/stray', interval=1.0 / RATE)
        run_intruder(process, stray, 'now taking /camera_2/tag_poses from /stray', 30)
        recorded = recorder.snapshot()
    finally:
        cameras.stop()
    messages = recorded['/epuck_0/odometry/filtered']
    assert len(messages) > 7 * RATE
    worst = max(fused_error(m, 0) for m in messages)
    print('robot 0 under a sole stray publisher: at most %.1f mm from its place' % (worst * 1e3))
    assert worst < TOLERANCE


def test_one_frame_of_10000_poses_costs_the_fusion_little(ros, launch):
    recorder, process, cameras = start_fusion(ros, launch)
    pid = node_pid(ros, '/fusion')
    try:
        def cpu_over(seconds, flood=None):
            before, start = cpu_seconds(pid), time.time()
            if flood is not None:
                cameras.send(2, flood)
            time.sleep(seconds)                       # a CPU measurement over wall time
            return (cpu_seconds(pid) - before) / (time.time() - start)
        quiet = cpu_over(3.0)
        recorder.clear()
        flood = frame_message(ros, time.time(), [0], np.random.default_rng(1))
        flood.tags = [flood.tags[0]] * 10000
        flooded = cpu_over(3.0, flood)
        wait_for_log(process.log_path, 'a frame of 10000 poses', 10)
        recorded = recorder.snapshot()
    finally:
        cameras.stop()
    print('fusion CPU: %.1f %% of a core, %.1f %% over the 3 s with one 10 000-pose frame'
          % (quiet * 100, flooded * 100))
    assert flooded < quiet + 0.1
    for j in range(ROBOTS):
        stamps = [m.header.stamp.to_sec() for m in recorded['/epuck_%d/odometry/filtered' % j]]
        assert len(stamps) > 2 * RATE and max(np.diff(stamps)) < 0.5


def write_bag(path, start, seconds):
    """A bag of the three cameras' frames and views over `seconds` from simulated time `start`."""
    import rosbag
    import rospy
    rng = np.random.default_rng(11)
    with rosbag.Bag(path, 'w') as bag:
        for i in range(3):
            view = arena_view(rospy, rospy.Time.from_sec(start))
            bag.write('/camera_%d/view' % i, view, rospy.Time.from_sec(start))
        for k in range(int(seconds * RATE)):
            t = start + 0.01 + k / RATE
            for i in range(3):
                bag.write('/camera_%d/tag_poses' % i, frame_message(rospy, t, range(ROBOTS), rng), rospy.Time.from_sec(t))


def test_two_bag_plays_in_a_row_are_both_fused(ros, launch, tmp_path):
    """Also a tracker on simulated time (no images: its diagnostics say so): its timers go on too."""
    from diagnostic_msgs.msg import DiagnosticArray
    from tycho_common.crop import polygon_yaml
    bag = str(tmp_path / 'frames.bag')
    write_bag(bag, 1000.0, 8.0)
    (tmp_path / 'camera_0_cropper.yaml').write_text(polygon_yaml([(0, 0), (100, 0), (100, 100)]))
    ros.set_param('/use_sim_time', True)
    try:
        recorder = fused_recorder(ros, range(ROBOTS))
        diagnostics = TopicRecorder(ros, {'/diagnostics': DiagnosticArray})
        process = launch.start(None, os.path.join(HERE, 'launch', 'fusion.launch'))
        tracker = launch.start(None, os.path.join(HERE, 'launch', 'cropped_tracker.launch'), crop_dir=str(tmp_path))
        wait_for_log(process.log_path, 'fusion: %d tags' % 50, 30)
        wait_for_log(tracker.log_path, 'markers on', 30)
        plays = []
        for run in range(2):
            recorder.clear()
            diagnostics.clear()
            subprocess.run(['rosbag', 'play', '--clock', '-q', bag], check=True, timeout=120,
                           stdout=subprocess.DEVNULL)
            plays.append((recorder.snapshot(), diagnostics.snapshot()['/diagnostics']))
    finally:
        ros.delete_param('/use_sim_time')
    counts = [[len(recorded['/epuck_%d/odometry/filtered' % j]) for j in range(ROBOTS)] for recorded, _ in plays]
    print('fused poses per robot of an 8 s bag: first play %s, second play %s' % tuple(counts))
    for run, (recorded, reports) in enumerate(plays):
        for j in range(ROBOTS):
            messages = recorded['/epuck_%d/odometry/filtered' % j]
            # The first frames of a play go out before the fusion has connected to the new player.
            assert len(messages) > 4 * RATE, (run, j)
            assert max(fused_error(m, j) for m in messages) < TOLERANCE
        for node in ('fusion', 'camera_0'):
            assert any(status.hardware_id == node for report in reports for status in report.status), \
                'no diagnostics of %s during play %d' % (node, run + 1)
    went_back = [line for line in log_lines(process.log_path) if 'time went back' in line]
    assert len(went_back) == 1 and re.search(r'from 100[78]\.\d+ to 1000\.', went_back[0]), went_back


@pytest.mark.parametrize('reader', ['fusion', 'consistency'])
def test_a_stray_that_speaks_first_off_the_clock_does_not_hold_a_camera(ros, launch, reader):
    # A stray publisher is the first to send camera 2's frames, stamped a day ahead, then stays
    # connected and silent: the camera's transformer (the test) is taken at its first frame, not after
    # the stray's idle time.
    import rosgraph
    from tycho_msgs.msg import TagPoses
    process = launch.start(None, os.path.join(HERE, 'launch', reader + '.launch'))
    wait_for(lambda: '/%s' % reader in dict(rosgraph.Master('/test').getSystemState()[1]).get('/camera_2/tag_poses', []),
             30, '%s subscribed to camera 2' % reader)
    ahead = frame_message(ros, time.time() + 86400, range(ROBOTS), np.random.default_rng(1))
    stray = ScriptedPublisher(rosgraph.get_master_uri(), '/camera_2/tag_poses', TagPoses._type, TagPoses._md5sum,
                              [serialised(ahead)], caller_id='/stray')
    stray.wait_sending()
    wait_for_log(process.log_path, 'ahead of this node\'s clock', 20)
    cameras = Cameras(ros, {2: list(range(ROBOTS))})
    try:
        wait_for_log(process.log_path, 'now taking /camera_2/tag_poses from %s' % ros.get_name(), 20)
    finally:
        cameras.stop()
        stray.close()
    log = open(process.log_path).read()
    assert '(nothing usable from /stray' in log and 'refused a message from %s' % ros.get_name() not in log
