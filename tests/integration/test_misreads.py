"""Misread tag IDs never reach a robot: the simulated arena draws wrong IDs and far copies of tags into
single cameras' images (a few per second), and still no camera's odometry and no fused pose is ever
more than 5 cm from its robot, and no ID without a robot is published, on any /camera_<i>/epuck_<j>/odom
or /epuck_<j>/odometry/filtered; a tag entering a camera's view is published from its second
detection. The long runs (both presets, 5 simulated minutes) are marked slow:
`tools/ws-env tools/run-tests -m slow`."""
import numpy as np
import pytest

from conftest import ORIGIN_ARG
from ros_helpers import record_misread_run
from tycho_sim.evaluation import first_detection_delays, misread_tally, position_errors

pytestmark = pytest.mark.integration
ROBOTS = 20
FAR = 0.05                  # m
MISREADS = {'wrong_id_rate': 0.05, 'far_jump_rate': 0.05}   # per camera and frame: 4.5 + 4.5 a second
SPEED = 0.5                 # the arena at half speed on simulated time (this 2-core machine)


def check(truth, cameras, fused, raw, label):
    tallies = {i: misread_tally(truth, cameras[i], set(range(ROBOTS)), FAR) for i in range(3)}
    injected = sum(1 for frames in raw.values() for _, ids in frames for j in ids if j >= ROBOTS)
    delays = [d for i in range(3) for d in first_detection_delays(raw[i], cameras[i])]
    errors = [e for j in range(ROBOTS) for e in position_errors(truth, fused[j], j)]
    fused_far, fused_ghosts, worst = sum(e > FAR for e in errors), sum(len(fused[j]) for j in range(ROBOTS, 50)), max(errors)
    print('%s: %d detections of IDs without a robot by the trackers; published per camera (poses, of IDs '
          'without a robot, > 5 cm off): %s; fused: %d outputs of IDs without a robot, %d > 5 cm off (worst '
          '%.1f mm); first detection → published: %s frames (%d appearances)'
          % (label, injected, ', '.join('%d %d %d' % tallies[i] for i in range(3)), fused_ghosts, fused_far,
             worst * 1e3, dict(zip(*np.unique(delays, return_counts=True))), len(delays)))
    assert injected > 0, 'no misread reached the trackers: the test would prove nothing'
    assert [(t.ghosts, t.far) for t in tallies.values()] == [(0, 0)] * 3
    assert (fused_ghosts, fused_far) == (0, 0)
    # Published from its second detection: the next frame, or the one after when the detector missed one.
    # (Counted from the tracker's first detection of the whole marker clear of the image's edge: nearer
    # the edge the transformer drops it, a tag standing there for as long as it stays.)
    assert delays and np.median(delays) == 1 and np.mean(np.array(delays) <= 2) >= 0.85


def run(ros, launch, calibration_dir, seconds, realism, seed):
    return record_misread_run(ros, launch, calibration_dir, seconds, SPEED, ROBOTS, arena_origin=ORIGIN_ARG,
                              seed=seed, realism=realism, **MISREADS)


def test_misreads_never_reach_a_robot(ros, launch, calibration_dir):
    check(*run(ros, launch, calibration_dir, 60.0, 'default', seed=41), label='default preset, 60 s')


@pytest.mark.slow
@pytest.mark.parametrize('realism', ['default', 'clean'])
def test_misreads_never_reach_a_robot_in_five_minutes(ros, launch, calibration_dir, realism):
    check(*run(ros, launch, calibration_dir, 300.0, realism, seed=42), label='%s preset, 300 s' % realism)
