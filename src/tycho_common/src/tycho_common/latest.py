"""Newest-message processing: a subscriber callback hands messages to a worker thread through a
one-message slot, so a slow consumer works on the newest message and drops stale ones (latency stays
bounded, instead of growing with a queue)."""
import threading


class LatestSlot(object):
    """Holds at most one item; `put` replaces (and counts as dropped) an item not yet taken."""

    def __init__(self):
        self._condition = threading.Condition()
        self._item = None
        self._closed = False
        self.dropped = 0

    def put(self, item):
        with self._condition:
            if self._item is not None:
                self.dropped += 1
            self._item = item
            self._condition.notify()

    def take(self, timeout=None):
        """The newest item, waiting up to `timeout` s; None on timeout or once closed."""
        with self._condition:
            if self._item is None and not self._closed:
                self._condition.wait(timeout)
            item, self._item = self._item, None
            return item

    def take_dropped(self):
        """How many items were dropped since the last call."""
        with self._condition:
            dropped, self.dropped = self.dropped, 0
            return dropped

    def close(self):
        with self._condition:
            self._closed = True
            self._condition.notify_all()


def serve_latest(slot, handle, is_shutdown):
    """Starts a daemon thread calling handle(item) with the newest item until is_shutdown()."""
    def loop():
        while not is_shutdown():
            item = slot.take(timeout=0.5)
            if item is not None:
                handle(item)
    thread = threading.Thread(target=loop, name='newest-message-worker')
    thread.daemon = True
    thread.start()
    return thread
