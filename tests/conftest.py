"""Shared fixtures. Integration tests get one roscore for the whole session, on a free port, with its
own ROS_HOME and log directory; the test process is itself a rospy node (`ros` fixture), and every
roslaunch a test starts (`launch` fixture) is stopped, with its whole process group, when the test
ends, pass or fail."""
import os
import subprocess
import sys
import tempfile
import warnings

import pytest

WORKSPACE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(WORKSPACE, 'tests'))

from ros_helpers import clear_parameters, forget_dead_nodes  # noqa: E402
from tycho_common.processes import Launches, start_roscore, stop_group  # noqa: E402
from tycho_sim.arena import load_layout  # noqa: E402
from tycho_sim.world import DEFAULT_BOARD_POSE  # noqa: E402


@pytest.fixture(scope='session')
def ros_home():
    with tempfile.TemporaryDirectory(prefix='tycho-test-ros-') as home:
        yield home


@pytest.fixture(scope='session')
def roscore(ros_home):
    """Environment (dict) of a running roscore private to this test session."""
    process, env = start_roscore(ros_home)
    try:
        yield env
    finally:
        stop_group(process)


@pytest.fixture(scope='session')
def ros(roscore):
    """The rospy module, with this test process initialised as a node."""
    import rospy
    rospy.init_node('tycho_tests', anonymous=True, disable_signals=True)
    return rospy


@pytest.fixture(autouse=True)
def topics_of_one_test(request):
    """Every subscriber and publisher a test makes through the `ros` node (its own, its recorders'
    and clocks') is unregistered when the test ends, so that no test's topics load the next ones."""
    if 'ros' not in request.fixturenames:
        yield
        return
    ros = request.getfixturevalue('ros')
    made, classes = [], (ros.Subscriber, ros.Publisher)

    def keeping(cls):
        def make(*args, **kwargs):
            topic = cls(*args, **kwargs)
            made.append(topic)
            return topic
        return make
    ros.Subscriber, ros.Publisher = keeping(classes[0]), keeping(classes[1])
    try:
        yield
    finally:
        ros.Subscriber, ros.Publisher = classes
        for topic in made:
            topic.unregister()


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """Keeps each phase's report on the test item, for the fixtures to see whether the test failed."""
    outcome = yield
    report = outcome.get_result()
    setattr(item, 'report_' + report.when, report)


@pytest.fixture
def launch(request, roscore, ros, ros_home):
    """Starts launch files for one test; stops them all afterwards and clears the parameters. When the
    test failed, the end of each launch's log is printed with it."""
    launches = Launches(roscore, ros_home)
    try:
        yield launches
    finally:
        started = [process for process, _ in launches.processes]
        launches.stop_all()
        clear_parameters(ros)
        left = forget_dead_nodes(ros)
        if left:    # said in pytest's summary: a node that does not unregister when it ends
            warnings.warn('%s: registrations of nodes that are gone removed from the master: %s'
                          % (request.node.nodeid, ', '.join(left)))
        report = getattr(request.node, 'report_call', None)
        if report is not None and report.failed:
            for process in started:
                with open(process.log_path, errors='replace') as stream:
                    print('--- end of %s' % process.log_path + '\n' + ''.join(stream.readlines()[-40:]))


# The simulated board: its default pose, given explicitly. (Where the board stands decides how its
# corners round to whole pixels: the calibrated scale varies by about 0.09 % (one standard deviation)
# from one pose to another; see tycho_transformer's README.)
ARENA_ORIGIN = DEFAULT_BOARD_POSE
ORIGIN_ARG = '[%g,%g,%g]' % ARENA_ORIGIN


def calibrate_sim(roscore, ros, ros_home, tmp_path_factory, camera_output):
    directory = str(tmp_path_factory.mktemp('calibration_' + camera_output))
    launches = Launches(roscore, ros_home)
    process = launches.start('tycho_launchers', 'transformer_calibration.launch', camera='sim',
                             calibration_dir=directory, arena_origin=ORIGIN_ARG, camera_output=camera_output)
    try:
        process.wait(300)
    except subprocess.TimeoutExpired:
        pytest.fail('transformer_calibration.launch did not end by itself; see %s' % process.log_path)
    finally:
        launches.stop_all()
        clear_parameters(ros)
    _, cameras = load_layout()
    missing = [c.name for c in cameras if not os.path.exists(os.path.join(directory, '%s_transformer.yaml' % c.name))]
    if missing:
        with open(process.log_path, errors='replace') as stream:
            tail = ''.join(stream.readlines()[-60:])
        pytest.fail('transformer_calibration.launch camera_output:=%s ended without calibrating %s; the end of %s:\n%s'
                    % (camera_output, ', '.join(missing), process.log_path, tail))
    return directory


@pytest.fixture(scope='session')
def calibration_dir(roscore, ros, ros_home, tmp_path_factory):
    """Runs transformer_calibration.launch camera:=sim once (raw images through image_proc, as the real
    cameras); the directory it wrote to."""
    return calibrate_sim(roscore, ros, ros_home, tmp_path_factory, 'raw')


@pytest.fixture(scope='session')
def rectified_calibration_dir(roscore, ros, ros_home, tmp_path_factory):
    """The same with the simulator's images drawn rectified (camera_output rectified)."""
    return calibrate_sim(roscore, ros, ros_home, tmp_path_factory, 'rectified')
