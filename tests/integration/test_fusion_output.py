"""The fusion's fast output path against real rospy subscribers: what they receive is what the
estimates say, and a subscriber that stops reading delays nobody."""
import math
import socket
import struct
import time

import numpy as np
import pytest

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


def stuck_subscriber(topic, type_name, md5sum, publisher_uri):
    """A TCPROS connection to a topic's publisher that is set up and then never read from."""
    import xmlrpc.client
    code, _, (protocol, host, port) = xmlrpc.client.ServerProxy(publisher_uri).requestTopic(
        '/stuck_subscriber', topic, [['TCPROS']])
    sock = socket.socket()
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)    # before connecting: a small window
    sock.connect((host, port))
    fields = [('callerid=/stuck_subscriber'), ('topic=' + topic), ('md5sum=' + md5sum), ('type=' + type_name)]
    body = b''.join(struct.pack('<I', len(f)) + f.encode() for f in fields)
    sock.sendall(struct.pack('<I', len(body)) + body)
    return sock


def test_fast_path_messages_are_what_rospy_subscribers_receive_and_a_stuck_one_blocks_nobody(ros):
    from nav_msgs.msg import Odometry
    from tf2_msgs.msg import TFMessage
    from tycho_fusion.filter import VX, VY, VYAW, X, Y, YAW
    from tycho_fusion.output import FusedPublisher
    output = FusedPublisher(ros, config(), [3, 7])
    recorder = TopicRecorder(ros, {'/epuck_3/odometry/filtered': Odometry, '/epuck_7/odometry/filtered': Odometry,
                                   '/tf': TFMessage})
    recorder.wait_connected(20)
    deadline = time.time() + 20
    while not (output.odometry[3].get_num_connections() and output.tf.get_num_connections()):
        assert time.time() < deadline
        time.sleep(0.1)
    sent = estimates(1234.5)
    output.publish(sent)
    recorder.wait_until(lambda m: all(m.values()), 10, 'the outputs')
    for e in sent:
        (msg,) = recorder.get('/epuck_%d/odometry/filtered' % e.tag_id)
        assert msg.header.stamp == ros.Time(1234, 500000000) and msg.header.frame_id == 'odom'
        assert msg.child_frame_id == 'base_link_%d' % e.tag_id
        assert (msg.pose.pose.position.x, msg.pose.pose.position.y) == (e.state[X], e.state[Y])
        assert (msg.pose.pose.orientation.z, msg.pose.pose.orientation.w) == pytest.approx(
            (math.sin(e.state[YAW] / 2), math.cos(e.state[YAW] / 2)))
        assert (msg.twist.twist.linear.x, msg.twist.twist.linear.y, msg.twist.twist.angular.z) == \
            (e.state[VX], e.state[VY], e.state[VYAW])
        pose = np.array(msg.pose.covariance).reshape(6, 6)
        assert np.allclose(pose[np.ix_((0, 1, 5), (0, 1, 5))], e.covariance[np.ix_((X, Y, YAW), (X, Y, YAW))])
    (tf,) = recorder.get('/tf')
    assert [t.child_frame_id for t in tf.transforms] == ['base_link_3', 'base_link_7']
    assert tf.transforms[1].transform.translation.x == sent[1].state[X]

    # A subscriber that never reads: its socket fills, it loses messages, everybody else gets theirs.
    import rosgraph
    uri = rosgraph.Master(ros.get_name()).lookupNode(ros.get_name())
    stuck = stuck_subscriber('/epuck_3/odometry/filtered', 'nav_msgs/Odometry', Odometry._md5sum, uri)
    while output.odometry[3].get_num_connections() < 2:
        assert time.time() < deadline + 10
        time.sleep(0.05)
    recorder.clear()
    # 500 ticks a second (17 times the fusion's rate): the stuck socket fills within seconds, and the
    # test's own rospy subscribers keep up on a loaded machine (a free-running burst made them drop).
    start, ticks = time.time(), 0
    while ticks < 3000 or (output.missed == 0 and ticks < 30000):
        output.publish(estimates(2000.0 + ticks / 30.0))
        ticks += 1
        time.sleep(max(0.0, start + ticks / 500.0 - time.time()))
    took = time.time() - start
    recorder.wait_until(lambda m: len(m['/epuck_7/odometry/filtered']) == ticks, 30, 'every output of tag 7')
    print('%d ticks with a stuck subscriber: %.2f s; it missed %d messages' % (ticks, took, output.missed))
    assert output.missed > 0 and took < ticks * 0.005
    assert len(recorder.get('/epuck_3/odometry/filtered')) >= ticks - 100   # the live subscriber of that topic
    stuck.close()
