"""One experiment's recording: two bags written by the real `rosbag record` (its C++ recorder), started
and stopped with confirmation, never outliving the node that started them.

- Names: tycho-experiment-YYYYmmdd-HHMMSS-summary.bag and …-video.bag, one timestamp for both.
- Start is confirmed once each record process is subscribed to every existing topic it should record.
- Stop: SIGINT, wait, then check that each bag is closed (no .bag.active left; one that is left is
  reindexed and renamed, and said so).
- Each record process gets SIGINT from the kernel when the thread that started it ends
  (PR_SET_PDEATHSIG): however the node ends, even by SIGKILL, the recorders close their bags.
"""
import ctypes
import os
import re
import shutil
import signal
import subprocess
import time

from tycho_common.bags import TICKS_TOPIC, VIDEO_IMAGES
from tycho_common.checks import Problem

# The original's topics, for cameras of any name ([^/]+: one namespace), and what re-processing needs:
# each camera's sub-pixel corners, the calibration its transformer used, and which frames the fusion
# took at each of its ticks.
SUMMARY_TOPICS = ['/([^/]+)/camera/image_rect_color/compressed', '/([^/]+)/camera/camera_info',
                  '/epuck_(.*)/odometry/filtered', '/([^/]+)/tracker/positions_stamped',
                  '/([^/]+)/tracker/marker_corners', '/([^/]+)/calibration',
                  '/([^/]+)/epuck_([0-9]+)/odom', '/([^/]+)/view', re.escape(TICKS_TOPIC), '/recorder/state']
#: {video}: each camera of the arena description with record_video (the original's camera 2).
VIDEO_TOPICS = [VIDEO_IMAGES.replace('{camera}', '{video}'), '/([^/]+)/camera/camera_info']


def video_topics(patterns, cameras):
    """`patterns` with each one holding {video} repeated for every camera name of `cameras` (none: left
    out)."""
    out = []
    for pattern in patterns:
        if '{video}' in pattern:
            out += [pattern.replace('{video}', re.escape(name)) for name in cameras]
        else:
            out.append(pattern)
    return out
_PR_SET_PDEATHSIG = 1


def bag_paths(directory, when, prefix='tycho-experiment', exists=os.path.exists):
    """(summary, video) bag paths in `directory` for a recording started at `when` (time.struct_time):
    one timestamp for both (the original took two and could differ by a second), and a number after
    it (-2, -3, …) when bags of that second exist already: an experiment restarted within the second
    never overwrites the one before."""
    stamp = time.strftime('%Y%m%d-%H%M%S', when)
    number = 1
    while True:
        name = stamp if number == 1 else '%s-%d' % (stamp, number)
        paths = tuple(os.path.join(directory, '%s-%s-%s.bag' % (prefix, name, kind)) for kind in ('summary', 'video'))
        if not any(exists(path) or exists(path + '.active') for path in paths):
            return paths
        number += 1


def matching(patterns, topics):
    """The topics (sorted) that one of the regular expressions matches whole, as rosbag's -e does."""
    compiled = [re.compile(p) for p in patterns]
    return sorted(t for t in topics if any(c.fullmatch(t) for c in compiled))


def record_command(binary, bag, patterns, node_name, buffer_mb):
    """argv of the C++ recorder writing `bag` from the topics matching `patterns`."""
    return [binary, '--regex', '--output-name', bag, '--buffsize', str(int(buffer_mb))] + list(patterns) + \
        ['__name:=' + node_name]


def disk_problem(directory, min_free_bytes):
    """Problem when `directory` has less than `min_free_bytes` free (or cannot be used), else None."""
    try:
        free = shutil.disk_usage(directory).free
    except OSError as error:
        return Problem('output directory', 'cannot record into %s: %s' % (directory, error))
    if free < min_free_bytes:
        return Problem('disk space', '%s has %.1f GB free, below min_free_gb %.1f: free some space or record '
                       'elsewhere (~output_dir)' % (directory, free / 1e9, min_free_bytes / 1e9))
    return None


def _die_with_parent():
    """In the child, before exec: SIGINT when the thread that started it ends (Linux)."""
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(_PR_SET_PDEATHSIG, signal.SIGINT)
    os.setpgrp()   # not in the launch's process group: a Ctrl-C reaches it through the node only


def start_recorder(command, log_path):
    """Popen of a record process that gets SIGINT when the calling thread ends."""
    log = open(log_path, 'ab')
    try:
        return subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                preexec_fn=_die_with_parent)
    finally:
        log.close()


def stop_recorder(process, timeout):
    """SIGINT (the recorder closes its bag), then SIGTERM, then SIGKILL; the exit status."""
    for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
        if process.poll() is not None:
            break
        process.send_signal(sig)
        try:
            process.wait(wait)
        except subprocess.TimeoutExpired:
            continue
    return process.wait()


def finish_bag(path, reindex):
    """(ok, what was done) for a bag whose recorder has ended: closed (path exists, no .active), or
    left active and repaired with reindex(active path) into `path`."""
    active = path + '.active'
    if os.path.exists(path) and not os.path.exists(active):
        return True, 'closed'
    if not os.path.exists(active):
        return False, 'not written (no %s or %s)' % (os.path.basename(path), os.path.basename(active))
    try:
        reindex(active)
        os.replace(active, path)
        backup = path + '.orig.active'        # rosbag reindex keeps the original under this name
        if os.path.exists(backup):
            os.unlink(backup)
    except Exception as error:   # rosbag raises several types on a broken bag
        return False, 'left active and could not be reindexed (%s): %s' % (error, active)
    return True, 'was left active: reindexed'


def reindex_bag(path):
    """`rosbag reindex` of a bag left active, in place (rosbag keeps a .orig.active copy, which finish_bag
    removes once the repaired bag is in place)."""
    subprocess.check_call(['rosbag', 'reindex', path], stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)


class RecorderProcesses(object):
    """The recorder's backend (tycho_recorder.machine): two `rosbag record` processes per recording, in
    the recorder node's namespace. `connected(node)`: the (topic, subscriber) pairs of a node's live
    outbound connections; `publishers()`: {topic: [publisher nodes]} at the master."""

    def __init__(self, params, directory, namespace, base_name, binary, publishers, connected):
        self.params, self.directory, self.namespace, self.base_name = params, directory, namespace, base_name
        self.binary, self.publishers, self.connected = binary, publishers, connected
        self._next = []      # (bag, patterns, kind) of the recording bag_paths() named

    def disk_problem(self):
        try:
            os.makedirs(self.directory, exist_ok=True)
        except OSError:
            pass      # said by the disk check
        return disk_problem(self.directory, self.params['min_free_gb'] * 1e9)

    def _wanted(self):
        bags = bag_paths(self.directory, time.localtime(), self.params['bag_prefix'])
        return [(bag, patterns, kind) for bag, patterns, kind in
                zip(bags, (self.params['summary_topics'], self.params['video_topics']), ('summary', 'video'))
                if patterns]

    def bag_paths(self):
        self._next = self._wanted()
        return [bag for bag, _, _ in self._next]

    def begin(self):
        """Starts the recorders of the bags bag_paths() named; their handles."""
        handles = []
        for bag, patterns, kind in self._next:
            name = '%s_%s_record' % (self.base_name, kind)    # in this node's namespace (roscpp names have no /)
            process = start_recorder(record_command(self.binary, bag, patterns, name, self.params['buffer_mb']),
                                     bag + '.log')
            handles.append((bag, process, self.namespace + name, patterns))
        return handles

    def exited(self, handles):
        return [bag for bag, process, _, _ in handles if process.poll() is not None]

    def unconfirmed(self, handles):
        """What keeps the start from being confirmed: a recorder that exited, or the existing topics to
        record whose publishers have no connection to their recorder yet (registration with the
        master comes before the connection: only a publisher's own bus information says that messages
        reach the recorder)."""
        dead = self.exited(handles)
        if dead:
            return ['(the recorder of %s exited: see %s.log)' % (b, b) for b in dead]
        publishers = self.publishers()
        connected, missing = {}, []
        for bag, _, recorder, patterns in handles:
            for topic in matching(patterns, publishers):
                for node in publishers[topic]:
                    if node not in connected:
                        connected[node] = self.connected(node)
                    if (topic, recorder) not in connected[node]:
                        missing.append('%s from %s (%s)' % (topic, node, os.path.basename(bag)))
        return missing

    def end(self, handles):
        """Stops the recorders and checks their bags: [(ok, what happened)] per bag."""
        outcomes = []
        for bag, process, _, _ in handles:
            status = stop_recorder(process, self.params['stop_timeout'])
            ok, what = finish_bag(bag, reindex_bag)
            outcomes.append((ok, '%s %s (recorder exit status %s)' % (os.path.basename(bag), what, status)))
        return outcomes

    def left_active(self):
        """Bags of this recorder's prefix left .active in its directory."""
        try:
            names = sorted(os.listdir(self.directory))
        except OSError:
            return []
        return [os.path.join(self.directory, n) for n in names
                if n.startswith(self.params['bag_prefix']) and n.endswith('.bag.active')]

    def finish(self, bag):
        return finish_bag(bag, reindex_bag)
