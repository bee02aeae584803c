"""Re-fusion through the fusion nodes themselves (reprocess fusion:=robot_localization, or replay:=true
with the built-in fusion): the re-transformed cameras' poses are written to a bag of the topics that
fusion reads, played with `rosbag play --clock` into that fusion alone (robot_localization's filters,
or tycho_fusion's node) on a private master with simulated time, and what it publishes is recorded.

The fusion nodes run on the played clock, so this takes the bag's length divided by the play rate;
they tick on their own timer, not at the recorded ticks, so the poses agree with the recorded ones
to what one frame fused a tick earlier or later changes (docs/reprocess.md gives the figures).

Nothing is lost on the way: the play waits until every topic it plays has its subscriber
(--wait-for-subscribers), the recorder until it is connected to every fused topic, and its queues
are unbounded. The fusion is done when the play's end marker, a second of simulated time after
the last frame, has arrived and nothing was published for QUIET seconds after it (the clock stops
with the play, and so do the fusion's timers).
"""
import os
import select
import subprocess
import sys
import threading
import time
import xml.etree.ElementTree as ElementTree

import yaml

from tycho_fusion.config import camera_inputs, frames_topic, robot_localization_nodes, view_topic
from tycho_recorder.reprocess import ReprocessError, frame_poses_of, pose_messages, raw_message, view_messages

PLAYED_FUSIONS = ('builtin', 'robot_localization')
END_TOPIC = '/reprocess/end'
END_AFTER = 1.0          # s of simulated time played after the last frame: the fusion's ticks past it
QUIET = 3.0              # s without a fused message after the end marker: the fusion is done
START_TIMEOUT = 120.0    # s for the fusion to subscribe, and the recorder to connect


def require_fusion(fusion):
    """ReprocessError naming the fix when `fusion`'s nodes are not installed."""
    import rospkg
    package = 'tycho_fusion' if fusion == 'builtin' else 'robot_localization'
    try:
        rospkg.RosPack().get_path(package)
    except rospkg.ResourceNotFound:
        raise ReprocessError('fusion %s: the package %s is not installed (Ubuntu: apt install ros-noetic-robot-'
                             'localization; Debian 12 does not package it): re-fuse with fusion:=builtin'
                             % (fusion, package) if fusion != 'builtin' else
                             'fusion builtin: the package tycho_fusion is not in ROS_PACKAGE_PATH: source the '
                             'workspace (devel/setup.bash)')


def fusion_launch_xml(fusion, settings, names, tags):
    """Launch XML of the fusion alone on simulated time, one input per camera of `names`: builtin,
    tycho_fusion's node with `settings` (robot_localization's keys and its own); robot_localization,
    one filter per tag of `tags` (as multi_camera.launch runs them)."""
    root = ElementTree.Element('launch')
    ElementTree.SubElement(root, 'param', name='/use_sim_time', value='true')
    if fusion == 'builtin':
        node = ElementTree.SubElement(root, 'node', pkg='tycho_fusion', type='fusion', name='fusion',
                                      output='screen', clear_params='true', required='true')
        params = dict(camera_inputs(settings, names), tags=[int(j) for j in tags])
        ElementTree.SubElement(node, 'rosparam').text = yaml.safe_dump(params, default_flow_style=None)
    else:
        robot_localization_nodes(names, settings, tags, root)
    return ElementTree.tostring(root, encoding='unicode')


def fusion_topics(fusion, names, tags):
    """(the topics the fusion reads, those it publishes that re-fusion keeps)."""
    if fusion == 'builtin':     # the inputs fusion_launch_xml gives it: NAME/odom
        reads = [frames_topic('%s/odom' % name) for name in names] + [view_topic('%s/odom' % name) for name in names]
    else:
        reads = ['/%s/epuck_%d/odom' % (name, j) for name in names for j in tags]
    from tycho_common.bags import TICKS_TOPIC
    fused = ['/epuck_%d/odometry/filtered' % j for j in tags]
    return reads, fused + ([TICKS_TOPIC] if fusion == 'builtin' else [])


def played_inputs(fusion, transformed, tags):
    """(time, topic, raw message, connection header) of what `fusion` reads of the transformed cameras,
    in time order: builtin, each camera's view (latched) and its frames' TagPoses; robot_localization,
    each camera's per-tag odometry (of the tags it fuses)."""
    from nav_msgs.msg import Odometry
    items = []
    for done in transformed:
        if fusion == 'builtin':
            items += view_messages(done)
            items += [(arrival, '/%s/tag_poses' % done.name, raw_message(message), None)
                      for arrival, message, _ in frame_poses_of(done)]
        else:
            served = {'/%s/epuck_%d/odom' % (done.name, j) for j in tags}
            items += [item for item in pose_messages(done, Odometry) if item[1] in served]
    return sorted(items, key=lambda item: item[0])


def write_input_bag(path, items):
    """The bag to play: `items` (played_inputs), and the end marker END_AFTER s after the last; the
    marker's time, or None when there is nothing to play."""
    import genpy
    import rosbag
    from std_msgs.msg import Empty
    if not items:
        return None
    end = items[-1][0] + END_AFTER
    with rosbag.Bag(path, 'w') as bag:
        for when, topic, raw, header in items:
            bag.write(topic, raw, genpy.Time.from_sec(max(when, 0.0)), raw=True, connection_header=header)
        bag.write(END_TOPIC, Empty(), genpy.Time.from_sec(end))
    return end


def _subscribed(master, topics):
    """The topics of `topics` that have no subscriber at `master` (rosgraph.Master)."""
    subscribers = dict(master.getSystemState()[1])
    return [topic for topic in topics if not subscribers.get(topic)]


def play_into_fusion(input_bag, launch_xml, reads, publishes, output_bag, rate, workdir, say=lambda text: None):
    """Plays `input_bag` into the fusion of `launch_xml` on a private master and records the topics it
    `publishes` into `output_bag`; returns how many messages were recorded. The fusion's log is in
    `workdir`. ReprocessError when the fusion does not start or the play fails."""
    import rosgraph
    from tycho_common.processes import Launches, start_roscore, stop_group
    core, env = start_roscore(workdir, point_here=False)
    launches, recorder = Launches(env, workdir), None
    try:
        launch_path = os.path.join(workdir, 'fusion.launch')
        with open(launch_path, 'w') as stream:
            stream.write(launch_xml)
        fusion = launches.start(None, launch_path)
        master = rosgraph.Master('/reprocess', master_uri=env['ROS_MASTER_URI'])
        deadline = time.monotonic() + START_TIMEOUT
        while _subscribed(master, reads):
            if fusion.poll() is not None or time.monotonic() > deadline:
                raise ReprocessError('the fusion did not start (nothing read %s); its log: %s'
                                     % (', '.join(_subscribed(master, reads)[:3]), fusion.log_path))
            time.sleep(0.2)
        # The recorder is a rospy node of the private master: a Python process of its own.
        recorder = subprocess.Popen([sys.executable, '-m', 'tycho_recorder.refusion', output_bag] + list(publishes),
                                    env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE, universal_newlines=True)
        _expect(recorder, 'ready', START_TIMEOUT)
        say('playing the cameras\' poses into the fusion at %g × real time' % rate)
        play = subprocess.run(['rosbag', 'play', '--clock', '-q', '--wait-for-subscribers', '-r', repr(float(rate)),
                               input_bag], env=env, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE, universal_newlines=True)
        if play.returncode:
            raise ReprocessError('rosbag play failed: %s' % play.stderr.strip().splitlines()[-1:])
        if fusion.poll() is not None:
            raise ReprocessError('the fusion stopped during the play; its log: %s' % fusion.log_path)
        recorder.stdin.write('played\n')
        recorder.stdin.flush()
        return int(_expect(recorder, 'done', None))
    finally:
        if recorder is not None:
            if recorder.poll() is None:
                recorder.stdin.close()      # a recorder still waiting to be told the play is over
            try:
                recorder.wait(5.0)
            except subprocess.TimeoutExpired:
                recorder.kill()
                recorder.wait()
        launches.stop_all()
        stop_group(core)


def _expect(recorder, kind, timeout):
    """The rest of the recorder's next line, which must start with `kind`; ReprocessError for its
    error, its end, or no line within `timeout` s."""
    if timeout is not None and not select.select([recorder.stdout], [], [], timeout)[0]:
        raise ReprocessError('the recorder of the fused poses did not connect to the fusion within %g s' % timeout)
    got, _, value = recorder.stdout.readline().strip().partition(' ')
    if got != kind:
        raise ReprocessError('recording the fused poses: %s' % (value or 'the recorder ended without finishing'))
    return value


def record_topics(topics, path, commands=sys.stdin, answers=sys.stdout):
    """The recorder (python3 -m tycho_recorder.refusion BAG TOPIC…, on the private master of its
    environment): a rospy node that subscribes to `topics` and to END_TOPIC, answers 'ready' once
    connected to a publisher of each, and, told 'played' (the play is over), waits for the end marker
    and QUIET s without a message, then writes what it received (at its simulated receipt times, with
    the publishers' connection headers) to the bag at `path`, and answers 'done COUNT' (or 'error
    TEXT')."""
    try:
        import rosbag
        import rospy
        rospy.init_node('reprocess_recorder', anonymous=True, disable_signals=True)
        lock, received, ended, last = threading.Lock(), [], threading.Event(), [time.monotonic()]

        def keep(message, topic):
            stamp = rospy.get_rostime()
            with lock:
                received.append((stamp, topic, message._buff, message._connection_header))
                last[0] = time.monotonic()

        subscribers = [rospy.Subscriber(topic, rospy.AnyMsg, keep, topic, tcp_nodelay=True) for topic in topics]
        rospy.Subscriber(END_TOPIC, rospy.AnyMsg, lambda message: ended.set())
        deadline = time.monotonic() + START_TIMEOUT
        while any(subscriber.get_num_connections() == 0 for subscriber in subscribers):
            if time.monotonic() > deadline:
                waiting = [s.name for s in subscribers if s.get_num_connections() == 0]
                raise RuntimeError('no publisher of %s' % ', '.join(waiting[:3]))
            time.sleep(0.1)
        answers.write('ready\n')
        answers.flush()
        commands.readline()
        if not ended.wait(60.0):
            raise RuntimeError('the end of the play never arrived')
        while time.monotonic() - last[0] < QUIET:
            time.sleep(0.2)
        with lock:
            kept = sorted(received, key=lambda item: item[0])
        with rosbag.Bag(path, 'w') as bag:
            for stamp, topic, data, header in kept:
                bag.write(topic, (header['type'], data, header['md5sum'], None, None), stamp, raw=True,
                          connection_header=header)
        answers.write('done %d\n' % len(kept))
    except Exception as error:      # said by the re-processing, which then stops
        answers.write('error %s: %s\n' % (type(error).__name__, str(error).replace('\n', ' ')))
    answers.flush()


if __name__ == '__main__':
    record_topics(sys.argv[2:], sys.argv[1])
