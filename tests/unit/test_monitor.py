"""What the monitoring shows: health levels, the RViz markers, the status table."""
import threading
import time

import rospy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from tycho_common.health import ERROR, OK, WARN, EventRate, camera_health
from tycho_monitor.scene import STALE, Robot, Trails, arena_markers, robot_colour
from tycho_monitor.status import StatusBoard, status_lines

CAMERA = {'expected_rate': 15.0, 'rate_warn': 0.9, 'rate_error': 0.5, 'latency_warn': 0.3}


def test_rates_over_the_last_second_and_camera_levels():
    rate = EventRate(window=1.0)
    for k in range(30):
        rate.add(10.0 + k / 15.0, 0.05)
    assert rate.rate(11.95) == 15.0 and abs(rate.mean(11.95) - 0.05) < 1e-12
    assert rate.rate(13.5) == 0.0 and rate.mean(13.5, 0.0) == 0.0
    # The clock goes back (a second rosbag play --clock): the later time line is forgotten.
    for k in range(15):
        rate.add(13.0 + k / 15.0)
    assert rate.rate(2.0) == 0.0
    for k in range(15):
        rate.add(2.0 + k / 15.0)
    assert rate.rate(2.95) == 15.0 and len(rate.events) == 15
    rate.add(3.0)
    rate.add(0.5)                                  # back again, seen first by add
    assert list(rate.events) == [(0.5, None)]
    assert camera_health(15.0, 15.0, 0.05, CAMERA) == (OK, 'tracking')
    assert camera_health(0.0, 0.0, 0.0, CAMERA) == (ERROR, 'no images')
    assert camera_health(5.0, 5.0, 0.05, CAMERA)[0] == ERROR
    assert camera_health(12.0, 12.0, 0.05, CAMERA)[0] == WARN
    assert camera_health(15.0, 9.0, 0.05, CAMERA) == (WARN, 'processing 9.0 of 15.0 images a second')
    assert camera_health(15.0, 15.0, 0.4, CAMERA) == (WARN, 'latency 400 ms')


def test_rates_are_read_while_callbacks_add():
    """The diagnostics timer reads while subscriber threads add (an unguarded deque raised 'mutated
    during iteration')."""
    rate = EventRate(window=0.01)
    stop = threading.Event()
    errors = []

    def add():
        while not stop.is_set():
            rate.add(time.monotonic(), 1.0)

    def read():
        try:
            end = time.monotonic() + 0.5
            while time.monotonic() < end:
                rate.total(time.monotonic())
        except RuntimeError as e:
            errors.append(e)
        stop.set()

    threads = [threading.Thread(target=add), threading.Thread(target=read)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not errors


def test_markers_of_robots_their_trails_and_the_views():
    trails = Trails(length=3)
    for k in range(5):
        drawn = trails.add([Robot(3, 0.1 * k, 0.0, 0.0, True), Robot(8, 1.0, 1.0, 1.0, False)])
    assert drawn[3] == [(0.2, 0.0), (0.30000000000000004, 0.0), (0.4, 0.0)]
    markers = arena_markers([Robot(3, 0.4, 0.0, 0.0, True), Robot(8, 1.0, 1.0, 1.0, False)], drawn,
                            [('camera_2', [(-1, -1), (1, -1), (1, 1), (-1, 1)])], 'odom', rospy.Time(5),
                            rospy.Duration(0.6)).markers
    by = {(m.ns, m.id): m for m in markers}
    assert by[('robots', 3)].color == robot_colour(3) and by[('robots', 8)].color == STALE
    assert (by[('robots', 3)].pose.position.x, by[('robots', 3)].scale.x) == (0.4, 0.07)
    assert by[('labels', 8)].text == '8 (stale)' and by[('labels', 3)].text == '3'
    assert len(by[('trails', 3)].points) == 3
    outline = by[('views', 0)].points
    assert len(outline) == 5 and (outline[0].x, outline[0].y) == (outline[-1].x, outline[-1].y)
    assert all(m.header.frame_id == 'odom' and m.lifetime == rospy.Duration(0.6) for m in markers)
    assert robot_colour(3) != robot_colour(4)
    assert 8 not in Trails(3).add([Robot(3, 0, 0, 0, True)])


def status(name, hardware, level, message, **values):
    return DiagnosticStatus(level=level, name=name, message=message, hardware_id=hardware,
                            values=[KeyValue(k, v) for k, v in values.items()])


def test_the_status_table_lists_each_camera_and_the_robots():
    board = StatusBoard()
    board.add(DiagnosticArray(status=[
        status('camera_0/tracker: tracker', 'camera_0', 0, 'tracking', **{'images (Hz)': '15.0'}),
        status('camera_2/tracker: tracker', 'camera_2', 2, 'no images', **{'images (Hz)': '0.0'}),
        status('camera_0/transformer: transformer', 'camera_0', 0, 'ok', **{'poses per frame': '12.0'}),
        status('consistency: consistency', 'camera_0', 1, 'up to 8.7 mm off the other cameras',
               **{'largest (mm)': '8.70'}),
        status('fusion: fusion', 'fusion', 1, '2 tags stale', tracked='18', stale='2', **{'stale tags': '4, 9'})]), 100.0)
    lines = status_lines(board, ['camera_0', 'camera_1', 'camera_2'], 101.0)
    assert lines[2].startswith('camera_0  OK     images  15.0 Hz') and 'transformer OK    poses 12.0' in lines[2]
    assert lines[2].endswith('| consistency WARN  8.70 mm')
    assert lines[3].startswith('camera_1  NONE') and 'consistency' not in lines[3]
    assert lines[4].startswith('camera_2  ERROR') and 'no images' in lines[4]
    assert lines[5].startswith('robots    WARN   18 tracked, 2 stale (4, 9)')
    assert status_lines(board, ['camera_0'], 110.0)[2].startswith('camera_0  SILENT')
