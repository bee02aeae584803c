"""Freed memory kept for reuse instead of handed back to the kernel.

glibc serves large blocks (a 2 MB grey frame, OpenCV's threshold images) with fresh mmap'd pages and
returns them on free, so every frame pays a page fault for each 4 kB it touches: measured in the
tracker, 4 500 faults and about 15 ms of CPU per 1620 × 1220 frame, a third of its cost. Raising
the thresholds makes glibc keep and reuse those blocks; the process then holds on to its peak
working set (a few frames' worth), which is what a tracker needs again for the next frame anyway.

A message far above a frame (a 65 MB image, refused) would leave its blocks held that way for good:
OversizeTrim hands the free memory back to the kernel once such a message is gone. That works in
glibc's main arena only (malloc_trim leaves the top of a thread's own arena), so every thread
allocates there: set before the node starts its first thread (rospy.init_node).
"""
import ctypes
import ctypes.util
import threading
import time

M_TRIM_THRESHOLD, M_MMAP_THRESHOLD, M_ARENA_MAX = -1, -3, -8      # mallopt parameters (malloc.h)
MMAP_THRESHOLD = 32 * 1024 * 1024                # glibc's largest allowed value on 64-bit machines
TRIM_THRESHOLD = 256 * 1024 * 1024


def _libc_function(name):
    try:
        return getattr(ctypes.CDLL(ctypes.util.find_library('c')), name)
    except (OSError, AttributeError, TypeError):
        return None


def keep_freed_memory():
    """Sets glibc's malloc to keep freed blocks below 32 MB for reuse, in one arena for all threads;
    True when it did (False on a C library without mallopt: nothing changes). Call it before any
    thread starts."""
    mallopt = _libc_function('mallopt')
    if mallopt is None:
        return False
    return all(bool(mallopt(parameter, value)) for parameter, value in
               ((M_MMAP_THRESHOLD, MMAP_THRESHOLD), (M_TRIM_THRESHOLD, TRIM_THRESHOLD), (M_ARENA_MAX, 1)))


def release_freed_memory():
    """Hands the memory that free blocks hold back to the kernel (every arena: glibc's malloc_trim);
    False on a C library without it."""
    trim = _libc_function('malloc_trim')
    if trim is None:
        return False
    trim(0)
    return True


class OversizeTrim(object):
    """seen(size) for each message received: for `linger` s after one of more than `threshold` bytes,
    the free memory goes back to the kernel at most once every `period` s, at the next messages. The
    large one's buffers are freed after it, and a connection's partial one only when it closes, which
    on a loaded machine may come many seconds after the last whole message."""

    def __init__(self, threshold=MMAP_THRESHOLD, linger=30.0, period=1.0, release=release_freed_memory,
                 clock=time.monotonic):
        self.threshold, self.linger, self.period = threshold, linger, period
        self.release, self.clock = release, clock
        self.until = self.last = -float('inf')
        self._lock = threading.Lock()

    def seen(self, size):
        now = self.clock()
        with self._lock:
            if size > self.threshold:
                self.until = now + self.linger
                return
            due = now <= self.until and now - self.last >= self.period
            if due:
                self.last = now
        if due:
            self.release()
