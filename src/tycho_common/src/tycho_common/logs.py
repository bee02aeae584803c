"""Rate-limited problem reports, and guards that keep a node's callbacks and threads alive.

A node reports each problem under a *kind*: a fixed name chosen by the code ('bad layout',
'unknown tag'), never derived from the input, so that no message text — random labels, frame ids,
numbers — can open a new kind. Each kind gets at most one line per period, and the whole node at most
`budget` lines per period whatever the kinds; what was held back is counted and said in one line at
the start of the next period.

rospy's *_throttle limits a call site instead, so a second, different problem in the same place would
go unreported for the whole period; and rospy prints a full traceback for every exception that
escapes a subscriber callback (about 100 lines each), and lets one end a Timer's thread for good.
"""
import functools
import time
import traceback


class ProblemLog(object):
    """report(kind, text): passes `text` to `log` unless a problem of the same kind was passed less
    than `period` seconds ago, or `budget` lines were already passed in this period."""

    def __init__(self, log, period=10.0, budget=20, clock=time.monotonic):
        self.log, self.period, self.budget, self.clock = log, period, budget, clock
        self.last = {}
        self._period_start = -float('inf')
        self._lines = 0
        self._held = 0
        self.total = 0          # every problem reported, logged or held back (for diagnostics)

    def report(self, kind, text):
        self.total += 1
        now = self.clock()
        if now - self._period_start >= self.period:
            if self._held:
                self.log('%d more problem reports held back in the last %g s (at most %d lines per %g s)'
                         % (self._held, self.period, self.budget, self.period))
            self._period_start, self._lines, self._held = now, 0, 0
        if now - self.last.get(kind, -float('inf')) < self.period or self._lines >= self.budget:
            self._held += 1
            return False
        self.last[kind] = now
        self._lines += 1
        self.log(text)
        return True


def unexpected(error):
    """One line about an unexpected exception: its type, text and where it was raised."""
    frames = traceback.extract_tb(error.__traceback__)
    where = ' at %s:%d' % (frames[-1].filename.rsplit('/', 1)[-1], frames[-1].lineno) if frames else ''
    return '%s: %s%s' % (type(error).__name__, str(error).replace('\n', ' ')[:300], where)


def guarded(problems, what):
    """Decorator: an exception raised by the function (a subscriber callback, a timer, a worker's
    handler) becomes one rate-limited line '<what>: unexpected error …' and the call returns None;
    the node goes on with the next input."""
    def decorate(function):
        @functools.wraps(function)
        def wrapper(*args, **kwargs):
            try:
                return function(*args, **kwargs)
            except Exception as error:
                problems.report('unexpected error in ' + what, '%s: unexpected error, input skipped (%s)'
                                % (what, unexpected(error)))
                return None
        return wrapper
    return decorate
