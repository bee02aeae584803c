"""Rate-limited problem reports: one log line per kind of problem and period.

rospy's *_throttle limits a call site, so a second, different problem in the same place (a bad layout
after a bad length, tag 7 after tag 3) would go unreported for the whole period. Here a problem's kind
is its text with the numbers taken out: each kind gets its line, a repeated one is not repeated.
"""
import re
import time

_NUMBER = re.compile(r'\d+(\.\d+)?')


class ProblemLog(object):
    """report(text): passes `text` to `log` unless a text of the same kind was passed less than
    `period` seconds ago."""

    def __init__(self, log, period=10.0, clock=time.monotonic):
        self.log, self.period, self.clock = log, period, clock
        self.last = {}

    def report(self, text):
        kind, now = _NUMBER.sub('#', text), self.clock()
        if now - self.last.get(kind, -float('inf')) >= self.period:
            self.last[kind] = now
            self.log(text)
