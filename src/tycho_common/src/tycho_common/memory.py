"""Freed memory kept for reuse instead of handed back to the kernel.

glibc serves large blocks (a 2 MB grey frame, OpenCV's threshold images) with fresh mmap'd pages and
returns them on free, so every frame pays a page fault for each 4 kB it touches: measured in the
tracker, 4 500 faults and about 15 ms of CPU per 1620 × 1220 frame, a third of its cost. Raising
the thresholds makes glibc keep and reuse those blocks; the process then holds on to its peak
working set (a few frames' worth), which is what a tracker needs again for the next frame anyway.
"""
import ctypes
import ctypes.util

M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3      # mallopt parameters (malloc.h)
MMAP_THRESHOLD = 32 * 1024 * 1024                # glibc's largest allowed value on 64-bit machines
TRIM_THRESHOLD = 256 * 1024 * 1024


def keep_freed_memory():
    """Sets glibc's malloc to keep freed blocks below 32 MB for reuse; True when it did (False on a
    C library without mallopt: nothing changes)."""
    name = ctypes.util.find_library('c')
    try:
        libc = ctypes.CDLL(name)
        mallopt = libc.mallopt
    except (OSError, AttributeError, TypeError):
        return False
    return bool(mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD)) and bool(mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD))
