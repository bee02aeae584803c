"""Validation of the inputs the Tycho nodes share: images, stamps, covariances. One place per kind;
each check returns None for a good input or a Problem (a fixed kind for rate limiting, and one line
saying what is wrong and what to do). Positions arrays are checked next to their codec
(tycho_common.positions), tag poses where the fusion reads them (tycho_fusion.intake).
"""
import collections
import time

import numpy as np

from tycho_common.params import Param, non_negative

Problem = collections.namedtuple('Problem', 'kind text')


def listed(ids, most=5):
    """Distinct ids, sorted, as text naming at most `most` of them: a problem about a thousand poses
    stays one short line."""
    ids = sorted(set(ids))
    return ', '.join(map(str, ids[:most])) + (' and %d more' % (len(ids) - most) if len(ids) > most else '')

#: Bytes per pixel of the encodings the image consumers accept (cv_bridge converts all of them).
IMAGE_ENCODINGS = {
    'mono8': 1, 'mono16': 2, 'bgr8': 3, 'rgb8': 3, 'bgra8': 4, 'rgba8': 4, '8UC1': 1, '8UC3': 3,
    'bayer_rggb8': 1, 'bayer_bggr8': 1, 'bayer_gbrg8': 1, 'bayer_grbg8': 1,
    'bayer_rggb16': 2, 'bayer_bggr16': 2, 'bayer_gbrg16': 2, 'bayer_grbg16': 2,
}
MAX_IMAGE_SIDE = 16384   # px; far above any camera here (1620 × 1220), far below what exhausts memory
MAX_IMAGE_PIXELS = 4096 * 4096   # twice a 4K camera's; one frame of 8000 × 8000 would cost a second to search


def image_problem(msg, what):
    """Problem of the sensor_msgs/Image `msg` (`what` names the receiver in the text) whose encoding,
    size, step or data length is not usable."""
    skipped = '%s: skipped a %r image %d x %d, step %d, %d bytes' % (what, msg.encoding, msg.width, msg.height,
                                                                   msg.step, len(msg.data))
    depth = IMAGE_ENCODINGS.get(msg.encoding)
    if depth is None:
        return Problem('image encoding', '%s: unsupported encoding. Publish bgr8, rgb8, mono8 or bayer_* images '
                       '(any of %s)' % (skipped, ', '.join(sorted(IMAGE_ENCODINGS))))
    if not (0 < msg.width <= MAX_IMAGE_SIDE and 0 < msg.height <= MAX_IMAGE_SIDE):
        return Problem('image size', '%s: width and height must be 1 … %d' % (skipped, MAX_IMAGE_SIDE))
    if msg.width * msg.height > MAX_IMAGE_PIXELS:
        return Problem('image size', '%s: more than %d pixels' % (skipped, MAX_IMAGE_PIXELS))
    if msg.step < msg.width * depth:
        return Problem('image step', '%s: step is below width × %d bytes per pixel' % (skipped, depth))
    if len(msg.data) != msg.step * msg.height:
        return Problem('image data', '%s: data must hold step × height = %d bytes' % (skipped, msg.step * msg.height))
    return None


#: How far a stamp may be from the receiving node's clock; one definition for every node.
STAMP_PARAMS = (
    Param('max_stamp_future', 0.1, float, 's a stamp may be ahead of this node\'s clock (clock offset '
          'between machines; under /use_sim_time at least 0.5 s, as /clock may arrive after the messages); '
          'later ones are refused: a stamp from the future would claim time to move', non_negative),
    Param('max_stamp_age', 5.0, float, 's a stamp may be behind this node\'s clock (camera and processing '
          'latency); older ones are refused', non_negative),
)


#: s the clock may trail the messages under simulated time: `rosbag play --clock` (or the simulator)
#: sends /clock and the messages on separate connections, and on a loaded machine a node takes a
#: message before the clock message sent ahead of it (0.1–0.25 s seen on two cores).
SIM_CLOCK_LAG = 0.5


class StampCheck(object):
    """Refuses stamps that are unset, not normalised, or further from `now` than the tolerances."""

    def __init__(self, max_future, max_age):
        self.max_future, self.max_age = max_future, max_age

    @classmethod
    def from_params(cls, params, simulated=False):
        """From STAMP_PARAMS; `simulated` (the node runs on /use_sim_time) allows SIM_CLOCK_LAG ahead."""
        future = params['max_stamp_future']
        return cls(max(future, SIM_CLOCK_LAG) if simulated else future, params['max_stamp_age'])

    def problem(self, secs, nsecs, now, what):
        """Problem of the stamp (secs, nsecs) of `what` received at `now` (s, the node's clock)."""
        if not nsecs < 1000000000:
            return Problem('stamp nanoseconds', '%s: stamp nanoseconds %d is not below 10^9; refused'
                           % (what, nsecs))
        if secs == 0 and nsecs == 0:
            return Problem('stamp zero', '%s: stamp 0 (unset); refused. Stamp messages with their capture time'
                           % what)
        if not now > 0:
            return Problem('no clock', '%s: this node has no clock yet (use_sim_time without /clock?); refused'
                           % what)
        ahead = secs + nsecs * 1e-9 - now
        if ahead > self.max_future:
            return Problem('stamp future', '%s: stamp %.3f s ahead of this node\'s clock (max_stamp_future %g); '
                           'refused. Synchronise the machines\' clocks' % (what, ahead, self.max_future))
        if -ahead > self.max_age:
            return Problem('stamp past', '%s: stamp %.3f s behind this node\'s clock (max_stamp_age %g); refused. '
                           'Replaying a bag? Use rosbag play --clock with /use_sim_time true'
                           % (what, -ahead, self.max_age))
        return None


def finite_numbers(values, count):
    """Whether `values` is a list or tuple of `count` finite real numbers (booleans are not numbers; an
    integer too large for a float is not finite)."""
    if not (isinstance(values, (list, tuple)) and len(values) == count
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)):
        return False
    try:
        return all(np.isfinite(float(v)) for v in values)
    except OverflowError:
        return False


def positive_semidefinite_3x3(covariances):
    """(k,) bool: which of the (k, 3, 3) matrices are finite, symmetric and positive semi-definite.

    By their principal minors (all of them, as semi-definiteness needs), each compared with the
    matrix's scale; no LAPACK call, whose thread pool costs more than these small matrices."""
    c = np.asarray(covariances, np.float64).reshape(-1, 3, 3)
    finite = np.isfinite(c).all(axis=(1, 2))
    c = np.where(finite[:, None, None], c, 0.0)
    scale = np.maximum(np.abs(c).max(axis=(1, 2), initial=0.0), 1e-300)
    tolerance = 1e-9 * scale
    symmetric = np.abs(c - c.transpose(0, 2, 1)).max(axis=(1, 2), initial=0.0) <= tolerance
    d0, d1, d2 = c[:, 0, 0], c[:, 1, 1], c[:, 2, 2]
    m01 = d0 * d1 - c[:, 0, 1] ** 2
    m02 = d0 * d2 - c[:, 0, 2] ** 2
    m12 = d1 * d2 - c[:, 1, 2] ** 2
    det = d0 * m12 - c[:, 0, 1] * (c[:, 0, 1] * d2 - c[:, 1, 2] * c[:, 0, 2]) \
        + c[:, 0, 2] * (c[:, 0, 1] * c[:, 1, 2] - d1 * c[:, 0, 2])
    return (finite & symmetric & (np.minimum(np.minimum(d0, d1), d2) >= -tolerance)
            & (np.minimum(np.minimum(m01, m02), m12) >= -tolerance * scale)
            & (det >= -tolerance * scale * scale))


#: s without a usable message after which a publisher loses its topic to another one that sends
IDLE_SWITCH = 2.0

Sender = collections.namedtuple('Sender', 'name connection')
Sender.__doc__ = """Who sent a message rospy received: the caller id its publisher gave (`name`) and the
connection it came on (`connection`, rospy's header dict of that connection: one object per
connection, compared by identity)."""


def publisher_of(msg):
    """The Sender of a message rospy received (from its connection header)."""
    header = getattr(msg, '_connection_header', None) or {}
    return Sender(header.get('callerid', ''), header)


class SourceLock(object):
    """One publisher per input topic: a camera's images come from its driver, its positions from its
    tracker, its tag poses from its transformer. The first connection heard keeps the topic; messages
    of another (a bag replayed onto the live system, a test script, a second node started by mistake)
    are refused while it does, with a Problem. The caller id in a connection's header is the
    publisher's own claim: a second connection that claims the source's name is refused too (one of
    them lies), and a topic goes over only to a publisher the master lists (`registered(topic)`: the
    set of registered publishers, or None when unknown).

    The topic goes over to another connection when its source's node is no longer registered at the
    master, or, with `idle_switch`, has sent no usable message for that long: a publisher that is
    connected but silent, or sends nothing usable, does not lock a working one out, and a restarted
    node (a new connection under the same name) takes its topic back that long after its last message.
    Without `idle_switch` (latched topics, sent once per connection) a new connection under the
    source's name takes the topic at once. `say(text)` is told of each change of source."""

    def __init__(self, registered, idle_switch=IDLE_SWITCH, say=None, clock=time.monotonic):
        self.registered, self.idle_switch = registered, idle_switch
        self.say, self.clock = say, clock
        self.sources = {}     # topic → [Sender of its source, when it last sent a usable message]

    def problem(self, topic, sender, what, usable=True):
        """None when a message of `sender` (a Sender) on `topic` is taken, else the Problem of refusing
        it; `usable`: whether the message itself passed its checks (an unusable one is taken from the
        source, for its own problem to be said, but does not count as the source sending)."""
        now = self.clock()
        source = self.sources.get(topic)
        if source is None or source[0].connection is sender.connection:
            if source is None:
                source = self.sources[topic] = [sender, -float('inf')]
            if usable:
                source[1] = now
            return None
        same_name = sender.name == source[0].name
        if not usable:
            return self._refusal(topic, sender, source[0], what, same_name, None)
        registered = self.registered(topic)
        if self.idle_switch is None:
            silent = False
        else:
            silent = now - source[1] > self.idle_switch
        if silent:
            reason = 'nothing usable from %s for %g s' % (source[0].name, self.idle_switch)
        elif same_name and self.idle_switch is None:
            reason = '%s reconnected' % sender.name
        elif not same_name and registered is not None and source[0].name not in registered:
            reason = '%s is no longer registered' % source[0].name
        else:
            return self._refusal(topic, sender, source[0], what, same_name, registered)
        if registered is not None and sender.name not in registered:
            return Problem('unregistered publisher', '%s: refused a message from a connection calling itself %s, '
                           'which the master does not list as a publisher of %s (a false caller id?)'
                           % (what, sender.name, topic))
        if self.say is not None:
            self.say('%s: now taking %s from %s (%s)' % (what, topic, sender.name, reason))
        self.sources[topic] = [sender, now]
        return None

    @staticmethod
    def _refusal(topic, sender, source, what, same_name, registered):
        if same_name:
            listed = '' if registered is None else ' (the master lists %s)' % ', '.join(sorted(registered))
            return Problem('forged caller id', '%s: refused a message from a second connection calling itself %s '
                           'while the first one sends: a publisher gives a false caller id%s' % (what, sender.name, listed))
        return Problem('second publisher', '%s: refused a message from %s: %s publishes this topic (a second '
                       'publisher: a bag played onto the live system? a second node?)' % (what, sender.name, source.name))
