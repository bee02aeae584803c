"""The recorder's state machine, without ROS: start and stop requests (ARGoS's status, the services)
applied in order by one thread, each recording's two bags started with confirmation and stopped with
a check that they are closed.

Requests wait in a queue that collapses to what it means, so that a flood of status messages is at
most two requests: whatever came, the queue ends in a stop (stop the recording, if any), a start
(start one, if none), or a stop then a start (a new recording, whatever is recording now). So an
experiment restarted quickly (Stopped, then Started 0.2 s later) always gets its own recording, and a
status flood leaves the recorder where the last message says within one start or stop.

Everything that starts or stops a process goes through a backend (tycho_recorder.recording's
RecorderProcesses for the real recorders), so the machine is tested without them.
"""
import os
import threading
import time

START, STOP = 'start', 'stop'
IDLE, STARTING, RECORDING, STOPPING, ERROR = 'idle', 'starting', 'recording', 'stopping', 'error'
CONFIRM_POLL = 0.2    # s between checks that the recorders subscribed
STOP_DELAY_POLL = 0.05   # s between looks at the clock while the last messages come in
STOP_DELAY_WALL = 10.0   # s of the monotonic clock beyond ~stop_delay after which a stopped ROS clock is
                         # not waited for


def collapsed(requests):
    """The shortest list of requests that means what `requests` (oldest first) mean."""
    if not requests:
        return []
    if requests[-1] == STOP:
        return [STOP]
    return [STOP, START] if STOP in requests else [START]


class Requests(object):
    """Start and stop requests put from any thread and taken, oldest first, by the machine's thread."""

    def __init__(self):
        self._pending = []
        self._condition = threading.Condition()

    def put(self, kind):
        """Queues `kind` (START or STOP); returns what is queued now."""
        with self._condition:
            self._pending = collapsed(self._pending + [kind])
            self._condition.notify()
            return list(self._pending)

    def take(self, timeout):
        """The oldest request, waiting up to `timeout` s; None if none came."""
        with self._condition:
            if not self._pending:
                self._condition.wait(timeout)
            return self._pending.pop(0) if self._pending else None


class Recorder(object):
    """What records: `backend` starts and stops the record processes, `publish_state(state, bags,
    reason)` says each change, `say(kind, text)` logs (rate-limited per kind), `clock()` is the ROS
    time (for ~duration), `monotonic()` the time to wait by."""

    def __init__(self, params, backend, publish_state, say, clock=time.time, monotonic=time.monotonic,
                 sleep=time.sleep):
        self.params, self.backend, self.publish_state, self.say = params, backend, publish_state, say
        self.clock, self.monotonic, self.sleep = clock, monotonic, sleep
        self.requests = Requests()
        self.recordings = None        # the backend's handles of the running recording
        self.bags = []
        self.started_at = None        # clock() of the confirmed start
        self.state = None
        self.set_state(IDLE, [], 'ready')

    def set_state(self, state, bags, reason):
        self.state = state
        self.publish_state(state, list(bags), reason)

    @property
    def recording(self):
        return self.recordings is not None

    def recover_left_active(self):
        """Bags left .active by a recorder that ended without closing them (this node killed, the
        machine off): each reindexed, and said so."""
        for active in self.backend.left_active():
            _, what = self.backend.finish(active[:-len('.active')])
            self.say('bag left active', 'recorder: found %s at start: %s' % (os.path.basename(active), what))

    def apply(self, kind):
        """Carries out one request."""
        if kind == START:
            if self.recording:
                self.say('start while recording', 'recorder: start asked while recording %s; nothing changed'
                         % ', '.join(self.bags))
                return
            self.start()
        elif self.recording:
            self.stop(delayed=True)
        else:
            self.say('stop while idle', 'recorder: stop asked, but nothing is recording; nothing changed')

    def start(self):
        problem = self.backend.disk_problem()
        if problem:
            self.set_state(ERROR, [], problem.text)
            self.say('start refused', 'recorder: start refused: ' + problem.text)
            return False
        self.bags = self.backend.bag_paths()
        self.set_state(STARTING, self.bags, 'waiting for the recorders to subscribe')
        self.recordings = self.backend.begin()
        deadline = self.monotonic() + self.params['start_timeout']
        while True:
            missing = self.backend.unconfirmed(self.recordings)
            if not missing:
                break
            if self.monotonic() > deadline:
                self.stop(error='the recorders did not subscribe within %g s to %s; recording stopped'
                          % (self.params['start_timeout'], ', '.join(missing[:5])))
                return False
            self.sleep(CONFIRM_POLL)
        self.started_at = self.clock()
        self.set_state(RECORDING, self.bags, 'subscribed to every existing topic to record')
        self.say('recording started', 'recorder: recording %s' % ', '.join(self.bags))
        return True

    def stop(self, error=None, delayed=False):
        """Stops both recorders and checks their bags; whether all went well. `delayed` (a stop asked
        for): first ~stop_delay s of the ROS clock, so that what was published up to the request (a
        camera pipeline's last frames are still on their way) reaches the bags."""
        self.set_state(STOPPING, self.bags, error or 'stopping')
        if delayed:
            self._wait_for_in_flight()
        outcomes = self.backend.end(self.recordings)
        self.recordings, self.started_at = None, None
        text = '; '.join(text for _, text in outcomes)
        ok = all(o for o, _ in outcomes) and not error
        self.set_state(IDLE if ok else ERROR, self.bags, '%s: %s' % (error, text) if error else text)
        self.say('recording stopped', 'recorder: %s%s' % ('%s: ' % error if error else '', text))
        return ok

    def _wait_for_in_flight(self):
        delay = self.params['stop_delay']
        until, deadline = self.clock() + delay, self.monotonic() + delay + STOP_DELAY_WALL
        while self.clock() < until and self.monotonic() < deadline:
            self.sleep(STOP_DELAY_POLL)

    def watch(self):
        """While recording: a recorder that died, or the disk filling, stops the recording."""
        if not self.recording:
            return
        dead = self.backend.exited(self.recordings)
        if dead:
            self.stop(error='the recorder of %s exited unexpectedly (see its .log)' % ', '.join(dead))
            return
        problem = self.backend.disk_problem()
        if problem:
            self.stop(error=problem.text)

    def serve(self, is_shutdown):
        """The machine's loop (the thread the record processes are tied to) until is_shutdown(); with
        ~duration, records at once and returns the exit status once that long was recorded (or the
        recording failed). Stops any recording at the end."""
        duration = self.params['duration']
        if duration:
            self.requests.put(START)
        try:
            while not is_shutdown():
                if duration and self.state == ERROR:
                    return 1
                if duration and self.started_at is not None and self.clock() - self.started_at >= duration:
                    return 0 if self.stop(delayed=True) else 1
                kind = self.requests.take(timeout=0.5)
                if kind is None:
                    self.watch()
                else:
                    self.apply(kind)
        finally:
            if self.recording:
                self.stop()
        return 0
