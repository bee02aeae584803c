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

from tycho_common.checks import Problem

SUMMARY_TOPICS = ['/camera_([0-9]+)/camera/image_rect_color/compressed', '/camera_([0-9]+)/camera/camera_info',
                  '/epuck_(.*)/odometry/filtered', '/camera_([0-9]+)/tracker/positions_stamped',
                  '/camera_([0-9]+)/epuck_([0-9]+)/odom', '/camera_([0-9]+)/view', '/recorder/state']
VIDEO_TOPICS = ['/camera_2/camera/image_rect_color', '/camera_([0-9]+)/camera/camera_info']
_PR_SET_PDEATHSIG = 1


def bag_paths(directory, when, prefix='tycho-experiment'):
    """(summary, video) bag paths in `directory` for a recording started at `when` (time.struct_time):
    one timestamp for both (the original took two and could differ by a second)."""
    stamp = time.strftime('%Y%m%d-%H%M%S', when)
    return tuple(os.path.join(directory, '%s-%s-%s.bag' % (prefix, stamp, kind)) for kind in ('summary', 'video'))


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
