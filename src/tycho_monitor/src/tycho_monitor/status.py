"""The terminal status view: one line per camera and one for the robots, from /diagnostics."""
import time

from tycho_common.health import (DROPPED, FRAMES, IMAGES, LARGEST, LATENCY, LEVEL_NAMES, MARKERS, OUTPUT, POSES,
                                 PROCESSED, REJECTED, STALE, STALE_TAGS, TRACKED)

STALE_AFTER = 3.0   # s: a status older than this shows as silent (its node stopped publishing)


class StatusBoard(object):
    """The newest DiagnosticStatus of each node, and when it came."""

    def __init__(self):
        self.latest = {}     # status name → (receive time, status)

    def add(self, array, now):
        for status in array.status:
            self.latest[status.name] = (now, status)

    def find(self, node_suffix, hardware_id=None):
        """(age s, status) of the newest status whose name starts with a node ending in `node_suffix`
        (e.g. '/tracker') and, if given, of that hardware; (None, None) when there is none."""
        for name, (when, status) in sorted(self.latest.items()):
            node = name.split(':', 1)[0]
            if node.endswith(node_suffix.strip('/')) and (hardware_id is None or status.hardware_id == hardware_id):
                return when, status
        return None, None


def _value(status, key, default='-'):
    for kv in status.values:
        if kv.key == key:
            return kv.value
    return default


def _level(status, when, now):
    if status is None:
        return 'NONE '
    if now - when > STALE_AFTER:
        return 'SILENT'
    return LEVEL_NAMES[min(int(ord(status.level) if isinstance(status.level, bytes) else status.level), 2)].ljust(5)


def status_lines(board, cameras, now):
    """The table's lines: a header, one line per camera (its tracker and transformer), the robots."""
    lines = ['Tycho status  %s' % time.strftime('%H:%M:%S'), '']
    for camera in cameras:
        when, tracker = board.find('/tracker', camera)
        t_when, transformer = board.find('/transformer', camera)
        if tracker is None:
            left = '%-9s NONE   no tracker diagnostics' % camera
        else:
            left = '%-9s %s  images %5s Hz  processed %5s Hz  dropped %4s Hz  markers %4s  latency %4s ms  %s' % (
                camera, _level(tracker, when, now), _value(tracker, IMAGES), _value(tracker, PROCESSED),
                _value(tracker, DROPPED), _value(tracker, MARKERS), _value(tracker, LATENCY), tracker.message)
        right = ('| transformer %s poses %4s' % (_level(transformer, t_when, now), _value(transformer, POSES))
                 if transformer is not None else '| transformer NONE')
        c_when, consistency = board.find('/consistency', camera)
        if consistency is not None:
            right += '  | consistency %s %s mm' % (_level(consistency, c_when, now), _value(consistency, LARGEST))
        lines.append(left + '  ' + right)
    when, fusion = board.find('/fusion')
    if fusion is None:
        lines.append('robots    NONE   no fusion diagnostics (robot_localization: see its own)')
    else:
        stale = _value(fusion, STALE_TAGS, '')
        lines.append('robots    %s  %s tracked, %s stale%s  rejected %s/s  output %s Hz  frames %s Hz  %s' % (
            _level(fusion, when, now), _value(fusion, TRACKED), _value(fusion, STALE),
            ' (%s)' % stale if stale else '', _value(fusion, REJECTED), _value(fusion, OUTPUT),
            _value(fusion, FRAMES), fusion.message))
    return lines
