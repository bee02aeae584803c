"""The recorder's state machine (tycho_recorder.machine) with a backend that stands in for the record
processes: requests in order and collapsed, a quick restart recorded, a flood bounded, confirmation
timeouts, dead recorders, the disk, ~duration, bags left active."""
import threading

import pytest

from tycho_common.checks import Problem
from tycho_recorder.machine import (ERROR, IDLE, RECORDING, START, STOP, Recorder, Requests, collapsed)

PARAMS = {'start_timeout': 1.0, 'duration': 0.0, 'stop_delay': 0.0}


class Backend(object):
    """Record processes that subscribe after `confirm_after` polls; everything asked is in `calls`."""

    def __init__(self):
        self.calls, self.recordings, self.confirm_after, self.dead, self.disk = [], 0, 1, [], None
        self.active = []

    def disk_problem(self):
        return self.disk

    def bag_paths(self):
        self.recordings += 1
        return ['/b/%d-summary.bag' % self.recordings, '/b/%d-video.bag' % self.recordings]

    def begin(self):
        self.calls.append(('begin', self.recordings))
        self.polls = 0
        return self.recordings

    def unconfirmed(self, handles):
        self.polls += 1
        return [] if self.polls > self.confirm_after else ['/camera_0/view from /camera_0/transformer']

    def exited(self, handles):
        return self.dead

    def end(self, handles):
        self.calls.append(('end', handles))
        return [(True, 'closed'), (True, 'closed')]

    def left_active(self):
        return self.active

    def finish(self, bag):
        self.calls.append(('finish', bag))
        return True, 'was left active: reindexed'


def machine(params=PARAMS, **clocks):
    backend, states, said = Backend(), [], []
    recorder = Recorder(params, backend, lambda state, bags, reason: states.append((state, bags, reason)),
                        lambda kind, text: said.append((kind, text)), sleep=lambda s: None, **clocks)
    return recorder, backend, states, said


@pytest.mark.parametrize('requests, meaning', [
    ([], []), ([START], [START]), ([STOP], [STOP]), ([START, START], [START]), ([STOP, START], [STOP, START]),
    ([START, STOP], [STOP]), ([STOP, START, STOP, START], [STOP, START]), ([START, STOP, START], [STOP, START]),
    ([STOP] * 3 + [START] * 4, [STOP, START])])
def test_waiting_requests_collapse_to_what_they_mean(requests, meaning):
    assert collapsed(requests) == meaning


def test_a_quick_restart_is_recorded_in_a_new_recording():
    recorder, backend, states, _ = machine()
    recorder.apply(START)
    for kind in (STOP, START):                     # Stopped, then Started 0.2 s later
        recorder.requests.put(kind)
    while True:
        kind = recorder.requests.take(timeout=0)
        if kind is None:
            break
        recorder.apply(kind)
    assert backend.calls == [('begin', 1), ('end', 1), ('begin', 2)]
    assert recorder.state == RECORDING and recorder.bags == ['/b/2-summary.bag', '/b/2-video.bag']


def test_a_flood_is_at_most_two_requests_and_ends_where_the_last_says():
    requests = Requests()
    for k in range(10000):
        queued = requests.put(START if k % 2 else STOP)
    assert queued == [STOP, START]
    assert [requests.take(0), requests.take(0), requests.take(0)] == [STOP, START, None]


def test_requests_from_other_threads_wake_the_machine():
    requests = Requests()
    threading.Timer(0.05, requests.put, args=(START,)).start()
    assert requests.take(timeout=10) == START


def test_start_waits_for_the_recorders_and_gives_up_after_start_timeout():
    now = [0.0]
    recorder, backend, states, said = machine(monotonic=lambda: now[0])
    backend.confirm_after = 3
    assert recorder.start() and [s for s, _, _ in states] == [IDLE, 'starting', RECORDING]
    assert said[-1] == ('recording started', 'recorder: recording /b/1-summary.bag, /b/1-video.bag')
    recorder.stop()
    backend.confirm_after = 10 ** 9

    def later(seconds):
        now[0] += seconds
    recorder.sleep = later
    assert not recorder.start()
    assert recorder.state == ERROR and 'did not subscribe within 1 s to /camera_0/view' in states[-1][2]
    assert backend.calls[-1] == ('end', 2) and not recorder.recording


def test_a_stop_asked_for_waits_stop_delay_of_the_ros_clock_and_not_forever_when_it_stopped():
    ros_time, wall = [50.0], [0.0]

    def sleep(seconds):
        wall[0] += seconds
        ros_time[0] += seconds * ros_rate[0]
    recorder, backend, states, _ = machine(dict(PARAMS, stop_delay=1.0), clock=lambda: ros_time[0],
                                           monotonic=lambda: wall[0])
    recorder.sleep = sleep
    for rate in (0.25, 0.0):                      # a slow simulation, then a paused one
        ros_rate = [rate]
        recorder.apply(START)
        ros_time[0], wall[0] = 50.0, 0.0
        recorder.apply(STOP)
        assert backend.calls[-1][0] == 'end' and recorder.state == IDLE
        assert (ros_time[0], wall[0]) == ((pytest.approx(51.0), pytest.approx(4.0)) if rate else
                                          (50.0, pytest.approx(11.0)))
    ros_rate = [1.0]
    recorder.start()
    ros_time[0], wall[0] = 50.0, 0.0
    backend.dead = ['/b/3-video.bag']
    recorder.watch()                              # an error stops at once
    assert wall[0] == 0.0 and recorder.state == ERROR


def test_repeated_requests_change_nothing_and_say_so():
    recorder, backend, _, said = machine()
    recorder.apply(STOP)
    recorder.apply(START)
    recorder.apply(START)
    assert [kind for kind, _ in said] == ['stop while idle', 'recording started', 'start while recording']
    assert backend.calls == [('begin', 1)]


def test_a_dead_recorder_or_a_full_disk_stops_the_recording():
    recorder, backend, states, _ = machine()
    recorder.start()
    backend.dead = ['/b/1-video.bag']
    recorder.watch()
    assert recorder.state == ERROR and 'exited unexpectedly' in states[-1][2] and not recorder.recording
    backend.dead = []
    recorder.start()
    backend.disk = Problem('disk space', '/b has 1.0 GB free, below min_free_gb 30.0')
    recorder.watch()
    assert recorder.state == ERROR and 'below min_free_gb' in states[-1][2]
    assert not recorder.start() and states[-1][0] == ERROR and backend.calls[-1] == ('end', 2)


def test_with_a_duration_it_records_that_long_then_ends():
    now = [100.0]
    recorder, backend, states, _ = machine(dict(PARAMS, duration=5.0), clock=lambda: now[0])

    def waiting(seconds):
        now[0] += seconds
    recorder.sleep = waiting
    stopped = []

    def is_shutdown():       # time passes between the machine's turns
        now[0] += 1.0
        stopped.append(recorder.state)
        return len(stopped) > 100
    assert recorder.serve(is_shutdown) == 0
    assert backend.calls == [('begin', 1), ('end', 1)] and recorder.state == IDLE


def test_bags_left_active_are_reindexed_at_start_and_said():
    recorder, backend, _, said = machine()
    backend.active = ['/b/tycho-experiment-20261218-101010-summary.bag.active']
    recorder.recover_left_active()
    assert backend.calls == [('finish', '/b/tycho-experiment-20261218-101010-summary.bag')]
    assert said == [('bag left active', 'recorder: found tycho-experiment-20261218-101010-summary.bag.active at '
                                        'start: was left active: reindexed')]
