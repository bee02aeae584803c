"""Misreads on purpose: tags that one camera sees wrong, to test what stops them downstream.

A real camera now and then reads a tag as another ID, or finds a marker where no tag is. Here, per
camera and frame, with given probabilities, a camera's image gets
- a wrong ID: one of the robots it sees wears, for that image only, another ID's tag (an ID of another
  robot or of none);
- a far jump: a robot's tag drawn once more somewhere else in its view (its ID far from the robot).
Only that camera's image changes; the other cameras and the ground truth see the scene as it is. The
choices are a function of (seed, camera, frame) alone.
"""
import math

import numpy as np

from tycho_sim.world import TAG_SIZE, Body, Layer, marker_corners_world

DICTIONARY_SIZE = 50


def decoys(scene, camera, rng, wrong_id_rate, far_jump_rate):
    """[Body]: the misread tags `camera` sees in this frame, drawn over the scene."""
    out = []
    tags = [(body, layer) for body in scene.bodies for layer in body.tags]
    if not tags:
        return out
    if rng.random() < wrong_id_rate:
        seen = [(body, layer) for body, layer in tags
                if camera.sees(camera.project(marker_corners_world(*body.layer_pose(layer), size=TAG_SIZE)))]
        if seen:
            body, layer = seen[int(rng.integers(len(seen)))]
            wrong = int(rng.integers(DICTIONARY_SIZE - 1))
            wrong += wrong >= layer.tag_id
            out.append(Body([Layer('tag', wrong, (0.0, 0.0))], *body.layer_pose(layer), radius=TAG_SIZE))
    if rng.random() < far_jump_rate:
        _, layer = tags[int(rng.integers(len(tags)))]
        half = np.asarray(scene.area_size) / 2
        for _ in range(20):
            x, y = rng.uniform(-half, half)
            yaw = rng.uniform(-math.pi, math.pi)
            if camera.sees(camera.project(marker_corners_world(x, y, yaw, size=TAG_SIZE))):
                out.append(Body([Layer('tag', layer.tag_id, (0.0, 0.0))], x, y, yaw, radius=TAG_SIZE))
                break
    return out


def misread_rng(seed, camera_index, frame):
    return np.random.default_rng([seed, camera_index, frame, 0x4d52])
