"""What a command run to its end costs: wall time, CPU time (its processes and theirs) and peak memory,
as the benchmarks that time one command print them."""
import collections
import resource
import subprocess
import time

Cost = collections.namedtuple('Cost', 'wall cpu peak_mb')


def run_timed(command, **kwargs):
    """Runs `command` (subprocess.run, check=True, output discarded unless `kwargs` say otherwise);
    its Cost. The peak is the largest of the processes this one has waited for so far."""
    kwargs.setdefault('stdout', subprocess.DEVNULL)
    before, wall = resource.getrusage(resource.RUSAGE_CHILDREN), time.time()
    subprocess.run(command, check=True, **kwargs)
    wall, after = time.time() - wall, resource.getrusage(resource.RUSAGE_CHILDREN)
    return Cost(wall, after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime, after.ru_maxrss / 1024.0)
