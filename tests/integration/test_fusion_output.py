"""The fusion's fast output path (tycho_fusion.wire) against real rospy and roscpp subscribers: what
they receive is what the estimates say, with the publisher's sequence numbers; a subscriber that stops
reading delays nobody, and receives whole messages again once it reads."""
import math
import time

import numpy as np
import pytest

from ros_helpers import wait_for
from tycho_common.probe import TopicRecorder

pytestmark = pytest.mark.integration


def config():
    import os
    import yaml
    from tycho_fusion.config import fusion_config
    workspace = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    with open(os.path.join(workspace, 'src', 'tycho_launchers', 'config', 'ukf_tycho.yaml')) as stream:
        return fusion_config(yaml.safe_load(stream))


def estimates(stamp, count=2):
    from tycho_fusion.engine import Estimate
    rng = np.random.default_rng(int(stamp * 10))
    out = []
    for tag in (3, 7)[:count]:
        A = rng.normal(size=(8, 8))
        out.append(Estimate(tag, stamp, rng.normal(size=8), A @ A.T, False))
    return out


def test_fast_path_messages_are_what_rospy_subscribers_receive(ros):
    from nav_msgs.msg import Odometry
    from tf2_msgs.msg import TFMessage
    from tycho_fusion.filter import VX, VY, VYAW, X, Y, YAW
    from tycho_fusion.output import FusedPublisher
    output = FusedPublisher(ros, config(), [3, 7])
    recorder = TopicRecorder(ros, {'/epuck_3/odometry/filtered': Odometry, '/epuck_7/odometry/filtered': Odometry,
                                   '/tf': TFMessage})
    recorder.wait_connected(20)
    wait_for(lambda: output.odometry[3].get_num_connections() and output.tf.get_num_connections(), 20, 'subscribers')
    sent = estimates(1234.5)
    output.publish(sent)
    output.publish(estimates(1234.6))
    recorder.wait_until(lambda m: all(len(v) == 2 for v in m.values()), 10, 'the outputs')
    for e in sent:
        msg, second = recorder.get('/epuck_%d/odometry/filtered' % e.tag_id)
        assert msg.header.stamp == ros.Time(1234, 500000000) and msg.header.frame_id == 'odom'
        assert (msg.header.seq, second.header.seq) == (1, 2)                 # the publisher's sequence
        assert msg.child_frame_id == 'base_link_%d' % e.tag_id
        assert (msg.pose.pose.position.x, msg.pose.pose.position.y) == (e.state[X], e.state[Y])
        assert (msg.pose.pose.orientation.z, msg.pose.pose.orientation.w) == pytest.approx(
            (math.sin(e.state[YAW] / 2), math.cos(e.state[YAW] / 2)))
        assert (msg.twist.twist.linear.x, msg.twist.twist.linear.y, msg.twist.twist.angular.z) == \
            (e.state[VX], e.state[VY], e.state[VYAW])
        pose = np.array(msg.pose.covariance).reshape(6, 6)
        assert np.allclose(pose[np.ix_((0, 1, 5), (0, 1, 5))], e.covariance[np.ix_((X, Y, YAW), (X, Y, YAW))])
    tf = recorder.get('/tf')[0]
    assert [t.child_frame_id for t in tf.transforms] == ['base_link_3', 'base_link_7']
    assert tf.transforms[1].transform.translation.x == sent[1].state[X]
    recorder.stop()


def transforms(stamp, count=1000):
    """One TF message of `count` transforms (about 100 kB: a socket that fills takes part of one)."""
    from tycho_fusion.serialise import transforms_bytes
    secs, nsecs = int(stamp), int(round((stamp % 1) * 1e9)) % 1000000000
    return transforms_bytes([(secs, nsecs, 'odom', 'base_link_%d' % k, 0.001 * k, -0.001 * k, 0.01 * k)
                             for k in range(count)])


#: A rospy subscriber in a process of its own: it prints the first stamp of each message it gets.
ROSPY_SUBSCRIBER = """
import sys
import rospy
from tf2_msgs.msg import TFMessage
rospy.init_node('rospy_subscriber')
rospy.Subscriber(sys.argv[1], TFMessage, lambda m: print(m.transforms[0].header.stamp.to_sec(), flush=True))
rospy.spin()
"""


def test_subscribers_that_stop_reading_block_nobody_and_receive_again(ros, roscore):
    """A rospy and a roscpp subscriber (topic_tools relay), each stopped with SIGSTOP: their sockets
    fill until they take only part of a message; another subscriber gets every message meanwhile; once
    they read again both receive whole messages again, without being disconnected."""
    import signal
    import subprocess
    import sys
    import threading
    from tf2_msgs.msg import TFMessage
    from tycho_fusion.wire import DirectPublisher
    topic = '/wire_test/tf'
    publisher = DirectPublisher(ros, topic, TFMessage)
    live = []
    counting = ros.Subscriber(topic, ros.AnyMsg, lambda m: live.append(len(m._buff)), queue_size=1000)
    relayed = TopicRecorder(ros, {'/wire_test/relayed': TFMessage}, keep=lambda m: m.transforms[0].header.stamp.to_sec())
    relay = subprocess.Popen(['rosrun', 'topic_tools', 'relay', topic, '/wire_test/relayed', '__name:=paused_relay'],
                             env=roscore, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    child = subprocess.Popen([sys.executable, '-c', ROSPY_SUBSCRIBER, topic], env=roscore, stdout=subprocess.PIPE,
                             stderr=subprocess.DEVNULL, universal_newlines=True)
    printed = []
    threading.Thread(target=lambda: [printed.append(float(line)) for line in child.stdout], daemon=True).start()
    subscribers = (relay, child)
    try:
        wait_for(lambda: publisher.get_num_connections() == 3, 60, 'three subscribers')
        # The relay advertises its output once it knows the type, from a first message.
        deadline = time.time() + 30
        while not (relayed.get('/wire_test/relayed') and printed):
            assert time.time() < deadline, 'nothing relayed or printed'
            publisher.publish(transforms(1999.0))
            ros.rostime.wallsleep(0.1)                    # a first message a tick, until one comes through
        for process in subscribers:
            process.send_signal(signal.SIGSTOP)
        del live[:]
        # 50 ticks a second of 100 kB: the two sockets fill within seconds, and the live subscriber
        # keeps up on a loaded machine.
        start, ticks = time.time(), 0
        while ticks < 300 or (publisher.cut < 2 and ticks < 6000):
            publisher.publish(transforms(2000.0 + ticks / 30.0))
            ticks += 1
            time.sleep(max(0.0, start + ticks / 50.0 - time.time()))   # 50 ticks a second, on wall time
        took = time.time() - start
        print('%d ticks with two subscribers not reading: %.2f s; %d messages missed, %d cut short'
              % (ticks, took, publisher.missed, publisher.cut))
        assert publisher.cut >= 2 and took < ticks * 0.05
        wait_for(lambda: len(live) == ticks, 30, 'every message at the live subscriber')
        assert set(live) == {len(transforms(0.0))}

        for process in subscribers:
            process.send_signal(signal.SIGCONT)
        later = 3000.0
        for k in range(100):
            publisher.publish(transforms(later + k / 30.0))
            ros.rostime.wallsleep(0.02)   # paces the ticks (wall time), as above
        wait_for(lambda: any(t >= later for t in printed), 60, 'the rospy subscriber to receive again')
        relayed.wait_until(lambda m: any(t >= later for t in m['/wire_test/relayed']), 60,
                           'the roscpp relay to receive again')
        assert relay.poll() is None and child.poll() is None
        assert publisher.get_num_connections() == 3                      # nobody was disconnected
    finally:
        for process in subscribers:
            process.send_signal(signal.SIGCONT)
            process.send_signal(signal.SIGINT)            # a node's clean end: it unregisters
            process.wait()
        counting.unregister()
        relayed.stop()
