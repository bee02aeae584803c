"""Helpers of the integration tests that publish to the nodes themselves."""
import time

#: The spec's worked example (tycho_transformer README): a calibration and one marker of tag 7.
EXAMPLE_CALIBRATION = 'x_offset: -800.0\ny_offset: 600.0\nangular_offset: 0.1\nscale_factor: 0.002\n'
EXAMPLE_MESSAGE = [7, 810, 590, 830, 591, 830, 611, 809, 610]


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


def log_lines(path, start=0):
    """The lines of a launch log from line `start` on."""
    with open(path, errors='replace') as stream:
        return stream.read().splitlines()[start:]
