#!/usr/bin/env python3
"""Benchmark of the transformer's two ways from pixels to the arena on the tilted simulated arena, on
the same frames: the original's similarity and the camera model, both from the transformer
calibration (the board at the centre, then laid down over each view: the simulator's tour; raw Bayer
images with lens distortion, rectified as image_proc does, tracked with the pipeline's detector
settings). Prints each
calibration's figures and its pose against the simulator's truth, then per camera the position and
yaw errors (RMS, p95, max, and where the worst is) of every tag detected in a run of robots — and,
for the floor that the detection leaves, through the simulator's true camera; last, the transformer's
cost per frame of 50 tags with either mapping.

    tools/ws-env python3 tests/benchmarks/camera_model.py [--seed S] [--frames N] [--realism default|clean]
"""
import argparse
import math
import os
import time

import numpy as np
import rospkg
import yaml

from tycho_common.positions import PositionsFrame
from tycho_sim.arena import Arena
from tycho_sim.world import DEFAULT_BOARD_POSE, TAG_HEIGHT
from tycho_tracker.tracker import MarkerTracker
from tycho_transformer.calibration import POSE_DEFAULTS, BoardCalibration, pose_summary, rectified_pinhole
from tycho_transformer.transform import frame_poses, tag_poses

FPS = 15.0


def tracker():
    config = os.path.join(rospkg.RosPack().get_path('tycho_launchers'), 'config', 'tracker_detector.yaml')
    with open(config) as stream:
        return MarkerTracker.from_config(dict(yaml.safe_load(stream), search='full'))


def calibrate(seed, realism, settings, max_frames):
    """{camera name: (similarity, PoseFit)} from the calibration scenario."""
    arena = Arena(scenario='calibration_board', seed=seed, realism=realism, arena_origin=DEFAULT_BOARD_POSE)
    detect = tracker()
    boards = {}
    for camera in arena.cameras:
        boards[camera.name] = BoardCalibration(30, pose=settings)
        boards[camera.name].set_intrinsics(rectified_pinhole(camera.info['P']), (camera.width, camera.height))
    for frame in range(max_frames):
        if all(board.complete for board in boards.values()):
            break
        arena.step(1.0 / FPS)
        for camera, image in zip(arena.cameras, arena.tracked_images(arena.render())):
            board = boards[camera.name]
            if not board.complete:
                ids, corners = detect.markers(image)
                board.add(PositionsFrame(0, 0, ids, corners))
    results = {}
    for camera in arena.cameras:
        board = boards[camera.name]
        similarity, residual, fit, problem = board.result()
        truth = camera.model_in_arena(DEFAULT_BOARD_POSE, TAG_HEIGHT)
        print('%s calibration after %d frames: similarity residual %.2f mm; %s'
              % (camera.name, frame, residual * 1e3, problem.text if problem else 'accepted'))
        if fit is not None:
            rotation_error = math.degrees(math.acos(min(1.0, (np.trace(fit.model.rotation @ truth.rotation.T) - 1) / 2)))
            off = (fit.model.centre - truth.centre) * 1e3
            print('  pose: %s\n  against the truth: optical centre %.2f mm off (%+.2f, %+.2f, %+.2f), orientation %.4f° off'
                  % (pose_summary(fit), np.linalg.norm(off), off[0], off[1], off[2], rotation_error))
        results[camera.name] = (similarity, fit.model if fit is not None and problem is None else None)
    return results


def track(results, seed, realism, frames):
    arena = Arena(robot_ids=range(20), seed=seed + 1, realism=realism, arena_origin=DEFAULT_BOARD_POSE)
    detect = tracker()
    kinds = ('similarity', 'camera model', 'true camera')
    errors = {camera.name: {kind: [] for kind in kinds} for camera in arena.cameras}
    truths = {camera.name: camera.model_in_arena(DEFAULT_BOARD_POSE, TAG_HEIGHT) for camera in arena.cameras}
    for _ in range(frames):
        arena.step(1.0 / FPS)
        images = arena.tracked_images(arena.render())
        truth = {t.tag_id: t for t in arena.ground_truth()}
        for camera, image in zip(arena.cameras, images):
            ids, corners = detect.markers(image)
            for kind, mapping in zip(kinds, results[camera.name] + (truths[camera.name],)):
                if mapping is None:
                    continue
                for pose in tag_poses(ids, corners, mapping, 'square_fit'):
                    true = truth.get(pose.tag_id)
                    if true is not None and camera.name in true.corners:
                        errors[camera.name][kind].append((math.hypot(pose.x - true.x, pose.y - true.y),
                                                          abs(math.remainder(pose.yaw - true.yaw, 2 * math.pi)),
                                                          true.x, true.y))
    for name, kinds in errors.items():
        for kind, rows in kinds.items():
            if not rows:
                print('%s %-12s: no calibration' % (name, kind))
                continue
            e = np.array(rows)
            worst = e[np.argmax(e[:, 0])]
            print('%s %-12s: %5d poses, position RMS %.2f mm, p95 %.2f mm, max %.2f mm (at %.2f, %.2f m); '
                  'yaw RMS %.3f°, p95 %.3f°'
                  % (name, kind, len(e), math.sqrt(np.mean(e[:, 0] ** 2)) * 1e3, np.percentile(e[:, 0], 95) * 1e3,
                     worst[0] * 1e3, worst[2], worst[3], math.degrees(math.sqrt(np.mean(e[:, 1] ** 2))),
                     math.degrees(np.percentile(e[:, 1], 95))))


def cost(results, repeats=2000):
    """Microseconds per frame of 50 tags through frame_poses (checks, both mappings)."""
    arena = Arena(robot_ids=range(50), seed=3, realism='clean', arena_origin=DEFAULT_BOARD_POSE)
    camera = arena.cameras[2]
    truths = [t for t in arena.ground_truth() if camera.name in t.corners]
    frame = PositionsFrame(0, 0, np.array([t.tag_id for t in truths]), np.array([t.corners[camera.name] for t in truths]))
    similarity, model = results[camera.name]
    model = model or camera.model_in_arena(DEFAULT_BOARD_POSE, TAG_HEIGHT)
    for kind, mapping in (('similarity', similarity), ('camera model', model)):
        start = time.perf_counter()
        for _ in range(repeats):
            frame_poses(frame, mapping, 50, (camera.width, camera.height), 'square_fit', (0.04, 0.25))
        print('transformer, %d tags per frame, %-12s: %.0f µs per frame'
              % (len(truths), kind, (time.perf_counter() - start) / repeats * 1e6))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--frames', type=int, default=150, help='frames of the tracking run')
    parser.add_argument('--realism', default='default')
    parser.add_argument('--calibration-frames', type=int, default=3000, help='most frames the calibration may take')
    parser.add_argument('--min-placements', type=int, default=POSE_DEFAULTS.min_placements)
    parser.add_argument('--max-view-error', type=float, default=POSE_DEFAULTS.max_view_error_mm,
                        help='mm: the calibration goes on until its pose leaves no more uncertainty in the view')
    args = parser.parse_args()
    results = calibrate(args.seed, args.realism, POSE_DEFAULTS._replace(min_placements=args.min_placements,
                                                                        max_view_error_mm=args.max_view_error),
                        args.calibration_frames)
    track(results, args.seed, args.realism, args.frames)
    cost(results)



if __name__ == '__main__':
    main()
