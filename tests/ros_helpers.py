"""Helpers of the integration tests that publish to the nodes themselves."""
import time

#: The original's worked example (tycho_transformer README): a calibration and one marker of tag 7.
EXAMPLE_CALIBRATION = 'x_offset: -800.0\ny_offset: 600.0\nangular_offset: 0.1\nscale_factor: 0.002\n'
EXAMPLE_MESSAGE = [7, 810, 590, 830, 591, 830, 611, 809, 610]


def wait_for(condition, timeout, what):
    """Until condition() holds (AssertionError naming `what` after `timeout` wall seconds)."""
    deadline = time.time() + timeout
    while not condition():
        assert time.time() < deadline, 'timed out after %g s waiting for %s' % (timeout, what)
        time.sleep(0.05)


def wait_for_log(path, text, timeout, start=0):
    """Until a line of the launch log `path` (from line `start` on) holds `text`."""
    wait_for(lambda: any(text in line for line in log_lines(path, start)), timeout, 'a log line with %r' % text)


def publish_until(publisher, make, condition, timeout, what, period=0.1):
    """Publishes make() every `period` wall seconds (a camera's pace) until condition() holds."""
    deadline = time.time() + timeout
    while not condition():
        assert time.time() < deadline, 'timed out after %g s waiting for %s' % (timeout, what)
        publisher.publish(make())
        time.sleep(period)


def wait_for_subscribers(publisher, timeout=30.0):
    deadline = time.time() + timeout
    while publisher.get_num_connections() == 0:
        assert time.time() < deadline, 'nobody subscribed to %s' % publisher.resolved_name
        time.sleep(0.1)


def image_message(ros, encoding, array, data=None):
    from sensor_msgs.msg import Image
    msg = Image()
    msg.header.stamp = ros.Time.now()
    msg.height, msg.width = array.shape[:2]
    msg.encoding = encoding
    msg.step = array.strides[0]
    msg.data = array.tobytes() if data is None else data
    return msg


def node_pid(ros, name):
    """Process id of the running node `name` (asked through its own XML-RPC API)."""
    import xmlrpc.client
    import rosgraph
    uri = rosgraph.Master(ros.get_name()).lookupNode(name)
    return xmlrpc.client.ServerProxy(uri).getPid(ros.get_name())[2]


def cpu_seconds(pid):
    """User + system CPU time of process `pid`, all its threads, from /proc."""
    import os
    with open('/proc/%d/stat' % pid) as stream:
        fields = stream.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / float(os.sysconf('SC_CLK_TCK'))


def memory_mb(pid, field='VmRSS'):
    """Memory of process `pid` in MB from /proc: VmRSS (resident now) or VmHWM (its peak)."""
    with open('/proc/%d/status' % pid) as stream:
        for line in stream:
            if line.startswith(field + ':'):
                return int(line.split()[1]) / 1024.0
    return float('nan')


def log_lines(path, start=0):
    """The lines of a launch log from line `start` on."""
    with open(path, errors='replace') as stream:
        return stream.read().splitlines()[start:]


def position(msg):
    return msg.header.stamp.to_sec(), msg.pose.pose.position.x, msg.pose.pose.position.y


def usable_detections(msg):
    """(stamp, [IDs]) of a MarkerCorners message's markers that the transformer takes (usable_markers)."""
    from tycho_common.positions import frame_of_message, usable_markers
    frame, size = frame_of_message(msg)
    return msg.header.stamp.to_sec(), usable_markers(frame, *size)[0].ids.tolist()


def record_misread_run(ros, launch, calibration_dir, seconds, speed, robots=20, **args):
    """Runs multi_camera.launch camera:=sim fusion:=builtin with `args` for `seconds` of simulated time
    (the arena at `speed`); returns (truth {stamp: {id: (x, y)}}, camera poses {camera: {id: [(t, x, y)]}},
    fused {id: [(t, x, y)]}, tracker detections {camera: [(t, [ids])]}: the IDs of the markers the
    transformer can use, whole and clear of the image's edge)."""
    from nav_msgs.msg import Odometry
    from tycho_msgs.msg import MarkerCorners
    from tycho_common.probe import SimClock, TopicRecorder
    odometry = {'/sim/epuck_%d/ground_truth' % j: Odometry for j in range(robots)}
    odometry.update({'/camera_%d/epuck_%d/odom' % (i, j): Odometry for i in range(3) for j in range(50)})
    odometry.update({'/epuck_%d/odometry/filtered' % j: Odometry for j in range(50)})
    poses = TopicRecorder(ros, odometry, keep=position)
    detections = TopicRecorder(ros, {'/camera_%d/tracker/marker_corners' % i: MarkerCorners for i in range(3)},
                               keep=usable_detections)
    clock = SimClock(ros)
    try:
        launch.start('tycho_launchers', 'multi_camera.launch', camera='sim', fusion='builtin', robot_count=robots,
                     calibration_dir=calibration_dir, use_sim_time='true', real_time_factor=speed,
                     last_tag=49, **args)
        poses.wait_until(lambda m: all(m['/epuck_%d/odometry/filtered' % j] for j in range(robots)), 120,
                         'fused output for every robot')
        # rospy connects topic by topic: record once all are connected, or a late one looks silent.
        poses.wait_connected(60)
        detections.wait_connected(60)
        poses.clear()
        detections.clear()
        clock.sleep(seconds, timeout=seconds / speed * 3 + 60)
        recorded, raw = poses.stop(), detections.stop()
    finally:
        clock.stop()
    truth = {}
    for j in range(robots):
        for t, x, y in recorded['/sim/epuck_%d/ground_truth' % j]:
            truth.setdefault(round(t, 6), {})[j] = (x, y)
    cameras = {i: {j: recorded['/camera_%d/epuck_%d/odom' % (i, j)] for j in range(50)} for i in range(3)}
    fused = {j: recorded['/epuck_%d/odometry/filtered' % j] for j in range(50)}
    return truth, cameras, fused, {i: raw['/camera_%d/tracker/marker_corners' % i] for i in range(3)}


def forget_dead_nodes(rospy):
    """Unregisters what nodes that no longer answer left at the master (as `rosnode cleanup`; ROS's
    rosnode API): the master would call `shutdown` on such a node's old XML-RPC port when a node of
    the same name starts, and a later test's node may have that port by then. Their names."""
    import rosgraph
    import rosnode
    from tycho_common.master import xmlrpc_server
    master = rosgraph.Master(rospy.get_name())
    nodes = {n for entries in master.getSystemState() for _, names in entries for n in names}
    dead = []
    for node in sorted(nodes - {rospy.get_name()}):
        try:
            xmlrpc_server(master.lookupNode(node), timeout=2.0).getPid(rospy.get_name())
        except Exception:                             # gone, or not answering: its registrations are stale
            dead.append(node)
    if dead:
        rosnode.cleanup_master_blacklist(master, dead)
    return dead


def clear_parameters(rospy):
    """Removes what launches put on the parameter server (roscore's own entries stay)."""
    for name in rospy.get_param_names():
        if not name.startswith(('/roslaunch', '/rosdistro', '/rosversion', '/run_id')):
            try:
                rospy.delete_param(name)
            except KeyError:
                pass


class VirtualDisplay(object):
    """An Xvfb X server of its own (1920 × 1080, GLX) for GUI tests: `with VirtualDisplay() as display:`
    gives its name (e.g. ':93'); screenshot(path) saves the whole screen as PNG. Xvfb picks a free
    display number itself and says it once it accepts clients (-displayfd)."""

    def __enter__(self):
        import os
        import subprocess
        read, write = os.pipe()
        self.process = subprocess.Popen(['Xvfb', '-displayfd', str(write), '-screen', '0', '1920x1080x24',
                                         '+extension', 'GLX', '-nolisten', 'tcp'], stdout=subprocess.DEVNULL,
                                        stderr=subprocess.DEVNULL, start_new_session=True, pass_fds=(write,))
        os.close(write)
        with os.fdopen(read) as stream:
            number = stream.readline().strip()
        if not number.isdigit():
            self.process.kill()
            raise RuntimeError('Xvfb did not start (exit status %s)' % self.process.wait())
        self.name = ':' + number
        return self

    def env(self):
        import os
        return dict(os.environ, DISPLAY=self.name)

    def run(self, *command):
        """Output of an X client command (xdotool, scrot) on this display."""
        import subprocess
        return subprocess.run(list(command), env=self.env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              check=True, timeout=30).stdout.decode()

    def screenshot(self, path):
        self.run('scrot', '-o', path)

    def __exit__(self, *exc):
        self.process.terminate()
        self.process.wait(10)
        return False


def tracking_topics(robots, cameras):
    """{topic: message class} a run of the simulated arena is judged by: each robot's truth and fused
    pose, each camera's tag poses."""
    from nav_msgs.msg import Odometry
    from tycho_msgs.msg import TagPoses
    topics = {'/sim/epuck_%d/ground_truth' % j: Odometry for j in range(robots)}
    topics.update({'/epuck_%d/odometry/filtered' % j: Odometry for j in range(robots)})
    topics.update({'/%s/tag_poses' % name: TagPoses for name in cameras})
    return topics


def calibrated_sim_session(node_name, calibration='board', arena='', **calibration_args):
    """Context manager for the benchmarks: a private roscore with this process as node `node_name` and
    the cameras of `arena` (an arena description's path; empty: the shipped one) calibrated —
    calibration 'board': by transformer_calibration.launch with `calibration_args` (e.g.
    real_time_factor); 'truth': the simulator's true camera poses, no calibration error
    (tycho_sim.arena.write_true_calibrations) —; gives (rospy, launches, home directory, calibration
    directory) and stops every launch and the roscore at the end."""
    import contextlib
    import os
    import tempfile

    from tycho_common.processes import Launches, start_roscore, stop_group
    from tycho_sim.arena import write_true_calibrations

    @contextlib.contextmanager
    def session():
        with tempfile.TemporaryDirectory(prefix='tycho-bench-') as home:
            core, env = start_roscore(home)
            import rospy
            rospy.init_node(node_name, anonymous=True, disable_signals=True)
            launches = Launches(env, home)
            directory = os.path.join(home, 'calibration')
            try:
                if calibration == 'truth':
                    write_true_calibrations(directory, arena or None)
                else:
                    launch_args = dict(calibration_args, **({'arena': arena} if arena else {}))
                    launches.start('tycho_launchers', 'transformer_calibration.launch', camera='sim',
                                   calibration_dir=directory, **launch_args).wait(600)
                    launches.stop_all()
                yield rospy, launches, home, directory
            finally:
                launches.stop_all()
                stop_group(core)
    return session()
