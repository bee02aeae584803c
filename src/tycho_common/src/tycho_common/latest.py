"""Newest-message processing: a subscriber callback hands messages to a worker thread through a
one-message slot, so a slow consumer works on the newest message and drops stale ones (latency stays
bounded, instead of growing with a queue)."""
import threading
import time

from tycho_common.logs import guarded


class LatestSlot(object):
    """Holds at most one item; `put` replaces (and counts as dropped) an item not yet taken, and
    returns it (or None)."""

    def __init__(self):
        self._condition = threading.Condition()
        self._item = None
        self._closed = False
        self.dropped = 0

    def put(self, item):
        with self._condition:
            replaced, self._item = self._item, item
            if replaced is not None:
                self.dropped += 1
            self._condition.notify()
            return replaced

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


def cpu_share_pause(busy, share):
    """Seconds to wait after `busy` s of work so that the work takes at most `share` of one core."""
    return busy * (1.0 / share - 1.0) if 0 < share < 1 else 0.0


class WorkerLoad(object):
    """What a newest-message worker did since the last report: items handled, their CPU time."""

    def __init__(self):
        self._lock = threading.Lock()
        self.handled, self.cpu = 0, 0.0

    def add(self, cpu):
        with self._lock:
            self.handled += 1
            self.cpu += cpu

    def take(self):
        """(items handled, CPU seconds they took) since the last call."""
        with self._lock:
            taken = self.handled, self.cpu
            self.handled, self.cpu = 0, 0.0
            return taken


def serve_latest(slot, handle, is_shutdown, problems, what, max_cpu_share=1.0):
    """Starts a daemon thread calling handle(item) with the newest item until is_shutdown(); returns
    the thread's WorkerLoad.

    No input can end the thread: an exception from `handle` is one rate-limited line of `problems`
    (a tycho_common.logs.ProblemLog) naming `what`, and the next item is handled as usual. After each
    item the thread pauses so that handling takes at most `max_cpu_share` of one core (its CPU time
    measured; items arriving meanwhile replace each other in the slot): an input that is costly to
    handle (an image of noise) cannot take more of the machine than that."""
    handle = guarded(problems, what)(handle)
    load = WorkerLoad()

    def loop():
        while not is_shutdown():
            item = slot.take(timeout=0.5)
            if item is None:
                continue
            started = time.thread_time()
            handle(item)
            busy = time.thread_time() - started
            load.add(busy)
            time.sleep(cpu_share_pause(busy, max_cpu_share))
    thread = threading.Thread(target=loop, name='newest-message-worker')
    thread.daemon = True
    thread.start()
    return load
