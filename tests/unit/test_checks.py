"""The shared input checks: images, stamps, covariances, view geometry."""
import numpy as np
import pytest
from sensor_msgs.msg import Image

from tycho_common.checks import StampCheck, image_problem, positive_semidefinite_3x3
from tycho_common.geometry import convex_polygon, inside_convex


def image(encoding='mono8', width=640, height=480, step=None, length=None):
    step = width * {'mono8': 1, 'bgr8': 3, 'mono16': 2}.get(encoding, 1) if step is None else step
    return Image(encoding=encoding, width=width, height=height, step=step,
                 data=bytes(step * height if length is None else length))


def test_images_of_every_broken_shape_are_refused_with_the_reason():
    assert image_problem(image(), 'tracker') is None
    assert image_problem(image('bgr8'), 'tracker') is None
    cases = {'image size': [image(width=0, step=640, length=307200),      # the image that killed the tracker
                            image(height=0), image(width=20000), image(width=8000, height=8000, length=0)],
             'image step': [image('bgr8', step=640)],
             'image data': [image(length=100), image(length=640 * 480 + 1)],
             'image encoding': [image('32FC1'), image('no_such_encoding')]}
    for kind, images in cases.items():
        for msg in images:
            problem = image_problem(msg, 'tracker')
            assert problem.kind == kind and problem.text.startswith('tracker: skipped a %r image' % msg.encoding)


def test_stamps_unset_unnormalised_or_far_from_the_clock_are_refused():
    check = StampCheck(max_future=0.5, max_age=5.0)
    now = 1000.0
    assert check.problem(999, 900000000, now, 'x') is None
    assert check.problem(1000, 400000000, now, 'x') is None
    expected = {(0, 0): 'stamp zero', (1000, 2 ** 32 - 1): 'stamp nanoseconds', (1001, 0): 'stamp future',
                (1000 + 86400, 0): 'stamp future', (4102444800, 0): 'stamp future', (994, 0): 'stamp past',
                (5, 0): 'stamp past'}
    for (secs, nsecs), kind in expected.items():
        assert check.problem(secs, nsecs, now, 'x').kind == kind, (secs, nsecs)
    assert 'rosbag play --clock' in check.problem(5, 0, now, 'x').text
    assert check.problem(1, 0, 0.0, 'x').kind == 'no clock'


def test_under_simulated_time_a_stamp_may_be_ahead_of_a_late_clock():
    params = {'max_stamp_future': 0.1, 'max_stamp_age': 5.0}
    assert StampCheck.from_params(params).max_future == 0.1
    replay = StampCheck.from_params(params, simulated=True)
    assert replay.problem(1000, 230000000, 1000.0, 'x') is None          # 0.23 s ahead: /clock not there yet
    assert replay.problem(1000, 600000000, 1000.0, 'x').kind == 'stamp future'
    assert StampCheck.from_params(dict(params, max_stamp_future=2.0), simulated=True).max_future == 2.0


def test_positive_semidefinite():
    good = [np.eye(3) * 1e-6, np.zeros((3, 3)), np.diag([1e-6, 1e-6, 0.0]),
            np.array([[2.0, 1.0, 0.0], [1.0, 2.0, 0.0], [0.0, 0.0, 1.0]])]
    bad = [-np.eye(3) * 1e-6, np.diag([1e-6, 1e-6, -1e-6]), np.array([[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
           np.array([[1.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]), np.full((3, 3), np.nan),
           np.diag([np.inf, 1.0, 1.0])]
    assert positive_semidefinite_3x3(good + bad).tolist() == [True] * len(good) + [False] * len(bad)
    assert positive_semidefinite_3x3(np.zeros((0, 3, 3))).shape == (0,)


@pytest.mark.parametrize('turning', [1, -1])
def test_points_inside_a_convex_view_with_a_margin(turning):
    square = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]])[::turning]
    points = [[1.0, 0.5], [2.05, 0.5], [2.2, 0.5], [-0.05, -0.05], [1.0, 1.2], [np.nan, 0.5], [20532, -22224]]
    assert inside_convex(points, square, margin=0.1).tolist() == [True, True, False, True, False, False, False]
    assert inside_convex(points, square).tolist()[:2] == [True, False]
    assert convex_polygon(square)
    assert not convex_polygon(square[:2]) and not convex_polygon([[0, 0], [1, 1], [2, 2]])
    assert not convex_polygon([[0, 0], [2, 0], [1, 0.2], [2, 1], [0, 1]]) and not convex_polygon([[0, 0], [1, np.inf], [1, 0]])


def connection(name):
    """A Sender as rospy's connection header makes it: one header dict per connection."""
    from tycho_common.checks import Sender
    return Sender(name, {'callerid': name})


def source_lock(registered, now):
    """(a SourceLock whose master has `registered` {topic: publishers}, its clock [now], what it said)."""
    from tycho_common.checks import SourceLock
    clock, said = [now], []
    return SourceLock(lambda topic: registered.get(topic), idle_switch=2.0, say=said.append, clock=lambda: clock[0]), \
        clock, said


def test_a_topic_keeps_its_publisher_while_it_is_registered_and_sends():
    registered = {'/camera_0/tracker/positions': {'/camera_0/tracker', '/play_1234'}}
    lock, clock, said = source_lock(registered, 100.0)
    topic = '/camera_0/tracker/positions'
    tracker, play = connection('/camera_0/tracker'), connection('/play_1234')
    assert lock.problem(topic, tracker, 'x') is None
    problem = lock.problem(topic, play, 'transformer: positions')
    assert problem.kind == 'second publisher' and '/play_1234' in problem.text and '/camera_0/tracker' in problem.text
    assert lock.problem('/camera_0/images', play, 'x') is None                        # another topic
    clock[0] += 1.9
    assert lock.problem(topic, tracker, 'x') is None                                  # sends: keeps it
    clock[0] += 1.9
    assert lock.problem(topic, play, 'x') is not None and not said
    registered[topic].discard('/camera_0/tracker')                                    # the tracker is gone
    assert lock.problem(topic, play, 'x') is None
    assert said == ['x: now taking %s from /play_1234 (/camera_0/tracker is no longer registered)' % topic]
    registered[topic].add('/camera_0/tracker')                                        # back: now the second
    assert lock.problem(topic, connection('/camera_0/tracker'), 'x') is not None


def test_a_connection_that_claims_the_sources_name_is_refused_while_the_source_sends():
    registered = {'/camera_2/tag_poses': {'/camera_2/transformer', '/intruder'}}
    lock, clock, said = source_lock(registered, 0.0)
    topic = '/camera_2/tag_poses'
    transformer, forged = connection('/camera_2/transformer'), connection('/camera_2/transformer')
    assert lock.problem(topic, transformer, 'fusion') is None
    for _ in range(5):
        clock[0] += 0.5
        problem = lock.problem(topic, forged, 'fusion')
        assert problem.kind == 'forged caller id' and '/intruder' in problem.text
        assert lock.problem(topic, transformer, 'fusion') is None
    # The transformer restarted: its old connection is silent, the new one (same name) takes over.
    restarted = connection('/camera_2/transformer')
    assert lock.problem(topic, restarted, 'fusion') is not None
    clock[0] += 2.1
    assert lock.problem(topic, restarted, 'fusion') is None
    assert said[-1].endswith('(nothing usable from /camera_2/transformer for 2 s)')
    # A silent source's topic never goes to a name the master does not list for it.
    clock[0] += 2.1
    problem = lock.problem(topic, connection('/camera_1/transformer'), 'fusion')
    assert problem.kind == 'unregistered publisher' and '/camera_1/transformer' in problem.text
    assert lock.problem(topic, connection('/intruder'), 'fusion') is None


def test_the_publisher_of_a_message_is_its_connection_header():
    from std_msgs.msg import Bool
    from tycho_common.checks import publisher_of
    msg = Bool()
    assert publisher_of(msg).name == ''
    header = {'callerid': '/camera_0/tracker', 'topic': '/x'}
    msg._connection_header = header
    assert publisher_of(msg).name == '/camera_0/tracker' and publisher_of(msg).connection is header


def test_a_silent_or_useless_source_loses_its_topic():
    from tycho_common.checks import SourceLock
    clock, said = [0.0], []
    lock = SourceLock(lambda topic: None, idle_switch=2.0, say=said.append, clock=lambda: clock[0])
    idle, camera, good = connection('/idle'), connection('/camera'), connection('/good')
    assert lock.problem('/images', idle, 'x') is None                                 # sends once, then nothing
    clock[0] += 1.0
    assert lock.problem('/images', camera, 'x') is not None                           # master unknown: kept
    clock[0] += 1.5
    assert lock.problem('/images', camera, 'x') is None and 'nothing usable from /idle for 2 s' in said[-1]
    for _ in range(3):                                                                # garbage does not count
        clock[0] += 1.0
        assert lock.problem('/images', camera, 'x', usable=False) is None
    assert lock.problem('/images', good, 'x', usable=False) is not None               # nor takes the topic
    assert lock.problem('/images', good, 'x') is None and said[-1].endswith('(nothing usable from /camera for 2 s)')
    never = SourceLock(lambda topic: None, idle_switch=None, clock=lambda: clock[0])  # latched topics
    assert never.problem('/view', connection('/transformer'), 'x') is None
    clock[0] += 1e6
    assert never.problem('/view', connection('/other'), 'x') is not None
    assert never.problem('/view', connection('/transformer'), 'x') is None            # restarted: sent again


def test_registered_publishers_are_asked_at_most_once_a_second():
    from tycho_common.master import RegisteredPublishers
    clock, asked = [0.0], []

    def lookup(uri, caller):
        asked.append((uri, caller))
        if len(asked) == 2:
            raise OSError('master gone')
        return {'/a': ['/n1']}
    publishers = RegisteredPublishers('http://m:1/', '/me', clock=lambda: clock[0], lookup=lookup)
    assert publishers.of('/a') == {'/n1'} and publishers.of('/b') == set()
    clock[0] += 1.0
    assert publishers.of('/a') is None                                                # unknown
    clock[0] += 1.0
    assert publishers.of('/a') == {'/n1'} and len(asked) == 3
