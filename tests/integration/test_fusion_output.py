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


def test_subscribers_that_stop_reading_block_nobody_and_receive_again(ros, roscore):
    """A rospy subscriber whose callback blocks and a roscpp one (topic_tools relay) stopped with
    SIGSTOP: their sockets fill until one takes only part of a message; every other subscriber gets
    every message meanwhile; once they read again both receive whole messages again."""
    import signal
    import subprocess
    import threading
    from nav_msgs.msg import Odometry
    from tycho_fusion.output import FusedPublisher
    output = FusedPublisher(ros, config(), [3, 7])
    live = TopicRecorder(ros, {'/epuck_7/odometry/filtered': Odometry, '/relayed_3': Odometry})
    released, after = threading.Event(), []

    def blocked(msg):
        released.wait()
        after.append(msg.header.stamp.to_sec())
    stuck = ros.Subscriber('/epuck_3/odometry/filtered', Odometry, blocked, queue_size=1)
    relay = subprocess.Popen(['rosrun', 'topic_tools', 'relay', '/epuck_3/odometry/filtered', '/relayed_3',
                              '__name:=paused_relay'], env=roscore, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        wait_for(lambda: output.odometry[3].get_num_connections() == 2 and output.odometry[7].get_num_connections(),
                 30, 'both subscribers of tag 3')
        # The relay advertises its output once it knows the type, from a first message.
        deadline = time.time() + 30
        while not live.get('/relayed_3'):                 # the rospy subscriber's callback blocks from the first on
            assert time.time() < deadline, 'nothing relayed'
            output.publish(estimates(1999.0))
            ros.rostime.wallsleep(0.1)                    # a first message a tick, until one comes through
        relay.send_signal(signal.SIGSTOP)
        live.clear()
        # 500 ticks a second (17 times the fusion's rate): the sockets fill within seconds, and the
        # test's own live subscribers keep up on a loaded machine (a free-running burst made them drop).
        start, ticks = time.time(), 0
        while ticks < 3000 or (output.odometry[3].cut == 0 and ticks < 60000):
            output.publish(estimates(2000.0 + ticks / 30.0))
            ticks += 1
            time.sleep(max(0.0, start + ticks / 500.0 - time.time()))   # 500 ticks a second, on wall time
        took = time.time() - start
        publisher = output.odometry[3]
        print('%d ticks with two subscribers of tag 3 not reading: %.2f s; %d messages missed, %d cut short'
              % (ticks, took, publisher.missed, publisher.cut))
        assert publisher.cut >= 1 and took < ticks * 0.005
        live.wait_until(lambda m: len(m['/epuck_7/odometry/filtered']) == ticks, 30, 'every output of tag 7')

        released.set()
        relay.send_signal(signal.SIGCONT)
        live.clear()
        later = 3000.0
        for k in range(200):
            output.publish(estimates(later + k / 30.0))
            ros.rostime.wallsleep(0.005)   # paces the ticks (wall time), as above
        wait_for(lambda: any(t >= later for t in after), 30, 'the rospy subscriber to receive again')
        live.wait_until(lambda m: any(msg.header.stamp.to_sec() >= later for msg in m['/relayed_3']), 30,
                        'the roscpp relay to receive again')
        assert relay.poll() is None
        assert output.odometry[3].get_num_connections() == 2                 # nobody was disconnected
    finally:
        released.set()
        relay.send_signal(signal.SIGCONT)
        relay.terminate()
        relay.wait()
        stuck.unregister()
        live.stop()
