"""Recording messages of many topics in a rospy node: the tests' and the demo's probe."""
import collections
import threading
import time

BIG_BUFFER = 64 * 1024 * 1024   # above one 1620 × 1220 bgr8 image


ImageSummary = collections.namedtuple('ImageSummary', 'header width height encoding step data_length')


def image_summary(msg):
    """What tests check of an Image, without keeping its megabytes of pixels."""
    return ImageSummary(msg.header, msg.width, msg.height, msg.encoding, msg.step, len(msg.data))


class TopicRecorder(object):
    """Subscribes to {topic: message class} and keeps every message received, per topic (or what
    keep(message) returns, when given)."""

    def __init__(self, rospy, topics, keep=None):
        self.rospy = rospy
        self.keep = keep
        self.lock = threading.Lock()
        self.messages = {topic: [] for topic in topics}
        self.subscribers = [rospy.Subscriber(topic, kind, self._store, callback_args=topic,
                                             queue_size=50, buff_size=BIG_BUFFER)
                            for topic, kind in topics.items()]

    def _store(self, msg, topic):
        if self.keep is not None:
            msg = self.keep(msg)
        with self.lock:
            self.messages[topic].append(msg)

    def wait_for_all(self, timeout):
        """Until every topic has a message (AssertionError naming the silent ones after `timeout`)."""
        deadline = time.time() + timeout
        while time.time() < deadline:
            with self.lock:
                silent = [t for t, msgs in self.messages.items() if not msgs]
            if not silent:
                return
            time.sleep(0.1)
        raise AssertionError('no message within %g s on: %s' % (timeout, ', '.join(sorted(silent))))

    def wait_connected(self, timeout):
        """Until every subscriber is connected to a publisher: rospy connects topic by topic, and a
        topic connected late would look like messages never sent."""
        deadline = time.time() + timeout
        while time.time() < deadline:
            unconnected = [s.name for s in self.subscribers if s.get_num_connections() == 0]
            if not unconnected:
                return
            time.sleep(0.1)
        raise AssertionError('not connected within %g s: %s' % (timeout, ', '.join(sorted(unconnected))))

    def wait_until(self, predicate, timeout, what):
        deadline = time.time() + timeout
        while time.time() < deadline:
            with self.lock:
                if predicate(self.messages):
                    return
            time.sleep(0.1)
        raise AssertionError('timed out after %g s waiting for %s' % (timeout, what))

    def get(self, topic):
        """A copy of what has been kept of `topic` so far."""
        with self.lock:
            return list(self.messages[topic])

    def clear(self):
        with self.lock:
            for msgs in self.messages.values():
                del msgs[:]

    def snapshot(self):
        with self.lock:
            return {t: list(m) for t, m in self.messages.items()}

    def stop(self):
        """Unsubscribes; returns {topic: [messages]}."""
        for subscriber in self.subscribers:
            subscriber.unregister()
        return self.snapshot()


class SimClock(object):
    """The /clock of a run on simulated time, for waiting in simulated seconds (a slower machine runs
    the simulation slower; waiting wall seconds would then see less of it)."""

    def __init__(self, rospy):
        from rosgraph_msgs.msg import Clock
        self.time = 0.0
        self.subscriber = rospy.Subscriber('/clock', Clock, self._tick, queue_size=10)

    def _tick(self, msg):
        self.time = msg.clock.to_sec()

    def now(self):
        return self.time

    def wait_until(self, sim_time, timeout):
        """Until /clock reaches `sim_time` (AssertionError after `timeout` wall seconds)."""
        deadline = time.time() + timeout
        while self.time < sim_time:
            if time.time() > deadline:
                raise AssertionError('simulated time %.1f s not reached in %g s (at %.1f s)'
                                     % (sim_time, timeout, self.time))
            time.sleep(0.02)

    def sleep(self, seconds, timeout):
        self.wait_until(self.time + seconds, timeout)

    def stop(self):
        self.subscriber.unregister()
