#!/usr/bin/env python3
"""Benchmark: the simulator's milliseconds per rendered 1620 × 1220 frame (20 robots, default
realism) and the detection rate per camera of the default preset with the tracker's default detector.

    tools/ws-env python3 tests/benchmarks/sim_render.py [--frames N]
"""
import argparse
import time

import cv2

from tycho_sim.arena import Arena
from tycho_common.aruco import MarkerDetector

RATE = 15.0


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--frames', type=int, default=150, help='frames per camera to time (default 150)')
    args = parser.parse_args()

    cv2.setNumThreads(1)   # as the simulator node does
    arena = Arena(scenario='robots', robot_ids=range(20), seed=0, realism='default')
    for _ in range(5):                         # textures are built on first sight
        arena.step(1 / RATE)
        arena.render()
    start = time.perf_counter()
    for _ in range(args.frames):
        arena.step(1 / RATE)
        arena.render()
    per_frame = (time.perf_counter() - start) / (args.frames * len(arena.cameras)) * 1e3
    print('render: %.2f ms per 1620x1220 frame (20 robots, default realism, %d frames per camera, '
          'scene step included)' % (per_frame, args.frames))

    detector = MarkerDetector()
    visible, detected = [0] * len(arena.cameras), [0] * len(arena.cameras)
    for _ in range(args.frames // 5):
        arena.step(5 / RATE)
        frames, truths = arena.render(), arena.ground_truth()
        for index, camera in enumerate(arena.cameras):
            ids = set(detector.detect(frames[index])[0].tolist())
            seen = {t.tag_id for t in truths if camera.name in t.corners}
            visible[index] += len(seen)
            detected[index] += len(seen & ids)
    for index, camera in enumerate(arena.cameras):
        print('detection rate %s: %.3f (%d of %d tags in view, default detector)'
              % (camera.name, detected[index] / float(max(visible[index], 1)), detected[index], visible[index]))


if __name__ == '__main__':
    main()
