"""The ROS master's and nodes' XML-RPC APIs (as documented for ROS 1), with a timeout on every call: a
node that accepts a connection and never answers cannot hold the caller."""
import threading
import time
import xmlrpc.client

from tycho_common.checks import IDLE_SWITCH, SourceLock

XMLRPC_TIMEOUT = 2.0     # s an XML-RPC call may take


class _TimeoutTransport(xmlrpc.client.Transport):

    def __init__(self, timeout):
        xmlrpc.client.Transport.__init__(self)
        self._timeout = timeout

    def make_connection(self, host):
        connection = xmlrpc.client.Transport.make_connection(self, host)
        connection.timeout = self._timeout
        return connection


def xmlrpc_server(uri, timeout=XMLRPC_TIMEOUT):
    """An XML-RPC proxy of `uri` whose calls give up after `timeout` s (socket.timeout, an OSError)."""
    return xmlrpc.client.ServerProxy(uri, transport=_TimeoutTransport(timeout))


def _answer(reply):
    code, status, value = reply
    if code != 1:
        raise OSError(status)
    return value


def topic_publishers(master_uri, caller_id):
    """{topic: [publisher node names]} as registered at the master (getSystemState)."""
    return {topic: list(nodes) for topic, nodes in _answer(xmlrpc_server(master_uri).getSystemState(caller_id))[0]}


def outbound_subscribers(master_uri, caller_id, node):
    """{(topic, subscriber)} of the live outbound connections of `node` (its getBusInfo); empty for a
    node that is gone or does not answer."""
    try:
        uri = _answer(xmlrpc_server(master_uri).lookupNode(caller_id, node))
        info = _answer(xmlrpc_server(uri).getBusInfo(caller_id))
    except (OSError, xmlrpc.client.Error, ValueError, TypeError):
        return set()
    return {(entry[4], entry[1]) for entry in info if entry[2] == 'o' and entry[5]}


class RegisteredPublishers(object):
    """Which nodes the master lists as publishers of a topic, asked at most once every `max_age` s
    (callers ask on every refused message). When the master cannot be reached, `None`: unknown."""

    def __init__(self, master_uri, caller_id, max_age=1.0, clock=time.monotonic, lookup=topic_publishers):
        self.master_uri, self.caller_id, self.max_age = master_uri, caller_id, max_age
        self._clock, self._lookup = clock, lookup
        self._lock = threading.Lock()
        self._asked, self._topics = -float('inf'), None

    def of(self, topic):
        """The set of nodes registered as publishers of `topic`, or None when unknown."""
        with self._lock:
            now = self._clock()
            if now - self._asked >= self.max_age:
                self._asked = now
                try:
                    self._topics = self._lookup(self.master_uri, self.caller_id)
                except (OSError, xmlrpc.client.Error, ValueError, TypeError):
                    self._topics = None
            return None if self._topics is None else set(self._topics.get(topic, ()))


def node_source_lock(caller_id, idle_switch=IDLE_SWITCH, say=None):
    """A SourceLock for a node's input topics, which asks this node's master who is registered."""
    import rosgraph
    return SourceLock(RegisteredPublishers(rosgraph.get_master_uri(), caller_id).of, idle_switch, say)
