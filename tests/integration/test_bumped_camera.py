"""A camera bumped during the run (the simulator's camera_bumps): from then on it films from where it
was moved to, and its poses through the old calibration are off by just that — the case the
consistency check and the recalibration from the robots have to catch."""
import math

import numpy as np
import pytest

from conftest import ARENA_ORIGIN, ORIGIN_ARG
from tycho_common.probe import SimClock, TopicRecorder
from tycho_sim.evaluation import truth_by_stamp

pytestmark = pytest.mark.integration
ROBOTS = 20
BUMP_AT, SHIFT = 12.0, (0.005, -0.002, 0.0)      # camera 1 moved 5 mm along world x, −2 mm along y


def offsets(recorded, camera, since, until):
    """Per pose of `camera` stamped in [since, until): its position minus the truth at its stamp (m)."""
    truths = truth_by_stamp({j: recorded['/sim/epuck_%d/ground_truth' % j] for j in range(ROBOTS)})
    out = []
    for frame in recorded['/%s/tag_poses' % camera]:
        t = frame.header.stamp.to_sec()
        truth = truths.get(frame.header.stamp)
        if truth is None or not since <= t < until:
            continue
        out += [(p.x - truth[p.id][0], p.y - truth[p.id][1])
                for p in frame.tags if p.id in truth]
    return np.array(out)


def test_a_bumped_camera_films_from_where_it_was_moved(ros, launch, calibration_dir):
    from nav_msgs.msg import Odometry
    from tycho_msgs.msg import TagPoses
    topics = {'/sim/epuck_%d/ground_truth' % j: Odometry for j in range(ROBOTS)}
    topics.update({'/camera_%d/tag_poses' % i: TagPoses for i in range(3)})
    recorder = TopicRecorder(ros, topics)
    clock = SimClock(ros)
    launch.start('tycho_launchers', 'multi_camera.launch', camera='sim', fusion='none', robot_count=ROBOTS,
                 calibration_dir=calibration_dir, arena_origin=ORIGIN_ARG, use_sim_time='true', real_time_factor=0.5,
                 camera_bumps='[[1,%g,%g,%g,%g,0,0,0,0]]' % ((BUMP_AT,) + SHIFT))
    try:
        clock.wait_until(BUMP_AT + 8.0, timeout=(BUMP_AT + 8.0) / 0.5 * 4 + 60)
    finally:
        clock.stop()
    recorded = recorder.stop()
    # Through the old calibration, a camera moved by d sees the tag plane moved by −d: in the arena
    # frame, −d turned by the board's yaw.
    c, s = math.cos(-ARENA_ORIGIN[2]), math.sin(-ARENA_ORIGIN[2])
    expected = -np.array([c * SHIFT[0] - s * SHIFT[1], s * SHIFT[0] + c * SHIFT[1]])
    for camera, moved in (('camera_0', False), ('camera_1', True), ('camera_2', False)):
        before, after = offsets(recorded, camera, 3.0, BUMP_AT), offsets(recorded, camera, BUMP_AT + 0.2, 1e9)
        assert len(before) > 200 and len(after) > 200, camera
        shift = np.median(after, axis=0) - np.median(before, axis=0)
        print('%s: median offset from the truth %s mm before the bump, %s mm after' % (
            camera, np.round(np.median(before, axis=0) * 1e3, 2), np.round(np.median(after, axis=0) * 1e3, 2)))
        assert np.linalg.norm(shift - (expected if moved else 0.0)) < 0.4e-3, camera
