#!/usr/bin/env python3
"""Benchmark of what misread tag IDs do, with and without the transformers' ID confirmation
(multi_camera.launch id_confirmation:=true|false), on the simulated arena with 20 robots and the
built-in fusion: per camera the poses published for IDs no robot carries and the poses more than 5 cm
from their robot, the same for the fused output, the fused accuracy, and the frames between a tag's
first detection by a camera and its first published pose. Runs the arena as it is, and with misreads
drawn on purpose (wrong IDs and far copies, 5 % each per camera and frame).

    tools/ws-env python3 tests/benchmarks/misreads.py [--seconds S] [--speed F] [--realism default|clean]
"""
import argparse
import os
import sys

import numpy as np

WORKSPACE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(WORKSPACE, 'tests'))

from ros_helpers import calibrated_sim_session, clear_parameters, record_misread_run  # noqa: E402
from tycho_sim.evaluation import first_detection_delays, misread_tally, position_errors, rmse  # noqa: E402

ROBOTS = 20


def fused_figures(truth, fused):
    errors = [e for j in range(ROBOTS) for e in position_errors(truth, fused[j], j)]
    ghosts = sum(len(fused[j]) for j in range(ROBOTS, 50))
    return ghosts, sum(e > 0.05 for e in errors), rmse(errors), np.percentile(errors, 95), max(errors)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--seconds', type=float, default=120.0, help='simulated seconds per run')
    parser.add_argument('--speed', type=float, default=0.5, help='real_time_factor of the arena')
    parser.add_argument('--realism', default='default')
    args = parser.parse_args()
    with calibrated_sim_session('misread_benchmark') as (rospy, launches, _, calibration):
        for injected in (False, True):
            misreads = {'wrong_id_rate': 0.05, 'far_jump_rate': 0.05} if injected else {}
            for confirmation in ('false', 'true'):
                try:
                    clear_parameters(rospy)   # nothing of the previous run stays
                    truth, cameras, fused, raw = record_misread_run(
                        rospy, launches, calibration, args.seconds, args.speed, ROBOTS, seed=0,
                        realism=args.realism, id_confirmation=confirmation, **misreads)
                finally:
                    launches.stop_all()
                label = '%s, %s misreads on purpose, id_confirmation %s' % (
                    args.realism, 'with' if injected else 'no', confirmation)
                print(label)
                for i in range(3):
                    tally = misread_tally(truth, cameras[i], set(range(ROBOTS)))
                    delays = first_detection_delays(raw[i], cameras[i])
                    latency = ('mean %.2f frames, max %d (%d appearances)' % (np.mean(delays), max(delays),
                                                                              len(delays))
                               if delays else 'no tag entered this camera\'s view')
                    print('  camera %d: %d poses, %d of IDs without a robot, %d > 5 cm from their robot; '
                          'first detection -> published: %s' % ((i,) + tuple(tally) + (latency,)))
                ghosts, far, error, p95, worst = fused_figures(truth, fused)
                print('  fused: %d outputs of IDs without a robot, %d > 5 cm; position RMSE %.2f mm, p95 %.2f mm, '
                      'max %.1f mm' % (ghosts, far, error * 1e3, p95 * 1e3, worst * 1e3))


if __name__ == '__main__':
    main()
