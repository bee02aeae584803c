"""Health of the nodes on /diagnostics (diagnostic_msgs through diagnostic_updater, the ROS convention):
rates over a short window of the node's clock, and the OK / WARN / ERROR levels with their reasons.

The window is 1 s and the updater publishes once a second, so a camera that stops shows ERROR within
2 s, and OK again within 2 s of its return (on the node's clock: simulated time in simulations).
"""
import collections
import threading

from tycho_common.params import Param, positive

OK, WARN, ERROR = 0, 1, 2
LEVEL_NAMES = ('OK', 'WARN', 'ERROR')
WINDOW = 1.0     # s


class EventRate(object):
    """Events (with an optional value each) over the last `window` s. When the clock goes back by more
    than the window (a new `rosbag play --clock`), the events of the later time line are forgotten.
    Safe across threads: subscriber callbacks add while the diagnostics timer reads."""

    def __init__(self, window=WINDOW):
        self.window = window
        self.events = collections.deque()
        self._lock = threading.Lock()

    def add(self, t, value=None):
        with self._lock:
            if self.events and t < self.events[-1][0] - self.window:
                self.events.clear()
            self.events.append((t, value))

    def _recent(self, now):
        with self._lock:
            if self.events and self.events[-1][0] > now + self.window:
                self.events.clear()
            while self.events and self.events[0][0] < now - self.window:
                self.events.popleft()
            return [v for t, v in self.events if t <= now]

    def rate(self, now):
        return len(self._recent(now)) / self.window

    def total(self, now):
        """The sum of the values over the window."""
        return sum(v for v in self._recent(now) if v is not None)

    def mean(self, now, default=float('nan')):
        values = [v for v in self._recent(now) if v is not None]
        return sum(values) / len(values) if values else default


CAMERA_HEALTH_PARAMS = (
    Param('expected_rate', 15.0, float, 'Hz, the camera\'s frame rate (diagnostics)', positive),
    Param('rate_warn', 0.9, float, 'diagnostics WARN below this fraction of expected_rate (images received or '
          'processed)', positive),
    Param('rate_error', 0.5, float, 'diagnostics ERROR below this fraction of expected_rate of images received',
          positive),
    Param('latency_warn', 0.3, float, 's from image stamp to positions above which diagnostics WARN', positive),
)


def camera_health(image_rate, processed_rate, latency, params):
    """(level, message) of a camera's tracker: images received and processed per second, latency (s)
    from image stamp to published positions, against CAMERA_HEALTH_PARAMS values."""
    expected = params['expected_rate']
    if image_rate < params['rate_error'] * expected:
        return ERROR, ('no images' if image_rate == 0 else 'images at %.1f Hz of %g' % (image_rate, expected))
    if image_rate < params['rate_warn'] * expected:
        return WARN, 'images at %.1f Hz of %g' % (image_rate, expected)
    if processed_rate < params['rate_warn'] * image_rate:
        return WARN, 'processing %.1f of %.1f images a second' % (processed_rate, image_rate)
    if latency > params['latency_warn']:
        return WARN, 'latency %.0f ms' % (latency * 1e3)
    return OK, 'tracking'


#: Every node that publishes /diagnostics declares this (diagnostic_updater's own name and default).
DIAGNOSTIC_PARAMS = (Param('diagnostic_period', 1.0, float, 's between two /diagnostics updates', positive),)


def start_diagnostics(rospy, hardware_id, task, fill, problems, period):
    """Publishes `task` on /diagnostics for `hardware_id` (e.g. camera_0), fill(stat) setting its level,
    message and values (a diagnostic_updater.DiagnosticStatusWrapper); updated every `period` s
    (~diagnostic_period) on the node's clock, by a timer of that period (not one polling the updater
    ten times a second: a few ms of CPU per second in every node). `problems`: the node's ProblemLog
    (an exception in fill is one line)."""
    import diagnostic_updater

    from tycho_common.logs import guarded
    updater = diagnostic_updater.Updater()
    updater.setHardwareID(hardware_id)
    updater.add(task, guarded(problems, 'diagnostics')(fill))
    rospy.Timer(rospy.Duration(period), guarded(problems, 'diagnostics')(lambda event: updater.force_update()), reset=True)
    return updater


# The values the nodes publish, by name: one definition for the nodes and the status view.
IMAGES, PROCESSED, DROPPED, MARKERS, LATENCY = 'images (Hz)', 'processed (Hz)', 'dropped (Hz)', 'markers per frame', \
    'latency (ms)'
FRAMES, POSES, HELD, REFUSED = 'frames (Hz)', 'poses per frame', 'held back (per s)', 'refused (per s)'
OFFSET, ROTATION, SCALE, LARGEST, COMPARED = 'offset x, y (mm)', 'rotation (deg)', 'scale (%)', 'largest (mm)', \
    'compared with'
LEFT_OUT = 'cameras left out'
TRACKED, STALE, STALE_TAGS, REJECTED, OUTPUT = 'tracked', 'stale', 'stale tags', 'rejected (per s)', 'output (Hz)'
