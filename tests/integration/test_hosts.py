"""Camera pipelines on another host: camera_2's pipeline in a roslaunch of its own with its own
address (127.0.0.2), against the master of the main launch (the simulator, the fusion and the
pipelines of cameras 0 and 1); the fused poses are as accurate as in one launch."""
import time

import pytest

from conftest import ORIGIN_ARG
from tycho_common.probe import SimClock, TopicRecorder
from tycho_sim.evaluation import TruthTrack, fused_errors, rmse

pytestmark = pytest.mark.integration
ROBOTS = 20
RMSE = 0.7e-3     # test_fusion.py's bound on the realistic chain in one launch
# The second host's address. Not as ROS_IP: a roscpp node (image_proc) whose ROS_IP is a loopback
# address listens on 127.0.0.1 alone, whatever it advertises, and 127.0.0.2 would refuse its
# subscribers; given as ROS_HOSTNAME it listens on every interface.
SECOND_HOST = {'ROS_IP': None, 'ROS_HOSTNAME': '127.0.0.2'}


def node_host(ros, name):
    """The host part of the XML-RPC address node `name` registered with the master."""
    import rosgraph
    uri = rosgraph.Master('/test_hosts').lookupNode(name)
    return uri.split('//', 1)[1].split(':', 1)[0]


def test_a_camera_pipeline_on_a_second_host(ros, launch, calibration_dir):
    from nav_msgs.msg import Odometry
    from tycho_msgs.msg import TagPoses
    truth = TopicRecorder(ros, {'/sim/epuck_%d/ground_truth' % j: Odometry for j in range(ROBOTS)})
    fused = TopicRecorder(ros, {'/epuck_%d/odometry/filtered' % j: Odometry for j in range(ROBOTS)})
    camera_2 = TopicRecorder(ros, {'/camera_2/tag_poses': TagPoses}, keep=lambda m: m.header.stamp.to_sec())
    clock = SimClock(ros)
    common = dict(camera='sim', calibration_dir=calibration_dir, arena_origin=ORIGIN_ARG)
    started = time.time()
    launch.start('tycho_launchers', 'multi_camera.launch', fusion='builtin', robot_count=ROBOTS,
                 last_tag=ROBOTS - 1, use_sim_time='true', real_time_factor=0.5, cameras='camera_0,camera_1', **common)
    try:
        # The main host first: a node takes its clock from /use_sim_time as it starts, and the
        # simulator's launch sets that before /clock ticks.
        clock.wait_until(0.1, timeout=120)
        host = launch.start('tycho_launchers', 'multi_camera.launch', extra_env=SECOND_HOST,
                            only_cameras='true', cameras='camera_2', **common)
        fused.wait_for_all(180)
        print('every robot fused %.0f s after the launches started' % (time.time() - started))
        # Cameras 0 and 1 may see every robot before camera 2's pipeline is up: wait for its poses.
        camera_2.wait_for_all(120)
        assert node_host(ros, '/camera_2/tracker') == '127.0.0.2', host.log_path
        assert node_host(ros, '/camera_2/transformer') == '127.0.0.2'
        assert node_host(ros, '/camera_0/tracker') == '127.0.0.1'
        assert node_host(ros, '/cameras_camera_2') == '127.0.0.2'
        start = clock.now()
        clock.wait_until(start + 20.0, timeout=20.0 / 0.5 * 4 + 30)
        recorded = dict(truth.stop(), **fused.stop())
        camera_2.stop()
    finally:
        clock.stop()
    positions = []
    for j in range(ROBOTS):
        errors = [e for e in fused_errors(recorded['/epuck_%d/odometry/filtered' % j],
                                          TruthTrack(recorded['/sim/epuck_%d/ground_truth' % j])) if e[0] >= start]
        assert len(errors) > 15 * 15, j
        positions += [e[1] for e in errors]
    print('camera_2 on a second host: fused position RMSE %.2f mm, max %.2f mm over %d outputs'
          % (rmse(positions) * 1e3, max(positions) * 1e3, len(positions)))
    assert rmse(positions) <= RMSE
