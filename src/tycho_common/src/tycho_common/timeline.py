"""Time that goes back: under /use_sim_time a second `rosbag play --clock`, a bag played with `-l` or a
restarted simulator starts the node's clock again from an earlier time. State kept on the old time
line (tracks, filters, trails) would then refuse or misplace everything of the new one; a node asks
its TimeLine on each step and starts that state afresh when it says so."""
import threading

#: s the clock may go back without being taken for a new time line (messages read by several threads)
BACK_TOLERANCE = 0.5


class TimeLine(object):
    """The newest time a node's clock showed."""

    def __init__(self, tolerance=BACK_TOLERANCE):
        self.tolerance = tolerance
        self.latest = None
        self._lock = threading.Lock()

    def went_back(self, now):
        """The time the clock went back from when `now` is earlier than the newest time seen (by more
        than the tolerance), else None."""
        with self._lock:
            latest = self.latest
            if latest is None or now > latest:
                self.latest = now
            elif now < latest - self.tolerance:
                self.latest = now
                return latest
            return None


def time_went_back(what, before, now):
    """The log line of a node whose time line started again."""
    return ('%s: time went back from %.3f to %.3f s (a new rosbag play --clock? a restarted simulator?): '
            'starting afresh' % (what, before, now))
