"""tycho_common: the supervisor's bookkeeping, the newest-message worker, parameters, files, logs."""
import pytest
from tycho_common.supervisor import DONE, EXITED, RUNNING, SILENT_ROUNDS, CalibrationWatch


def test_done_when_every_camera_reports_false_or_exits():
    watch = CalibrationWatch(['camera_0', 'camera_1'])
    assert not watch.finished
    watch.on_presence('camera_0', False, False)   # not started yet: still waiting
    assert not watch.finished
    watch.on_alive('camera_0', True)
    watch.on_presence('camera_1', True)
    watch.on_alive('camera_0', False)
    assert watch.state['camera_0'] == DONE and not watch.finished
    watch.on_presence('camera_1', False, False)   # it exited; its final alive=false was lost
    assert watch.state['camera_1'] == EXITED and watch.finished
    watch.on_alive('camera_1', True)              # a stale message changes nothing
    assert watch.finished


def test_a_calibrator_that_leaves_pings_unanswered_is_gone_only_when_it_keeps_silent():
    watch = CalibrationWatch(['camera_0'])
    watch.on_presence('camera_0', True)
    for _ in range(SILENT_ROUNDS - 1):            # a busy machine: a ping or two unanswered
        watch.on_presence('camera_0', True, False)
    watch.on_presence('camera_0', True)
    assert watch.state['camera_0'] == RUNNING
    for _ in range(SILENT_ROUNDS):                # crashed: still registered, never answering
        watch.on_presence('camera_0', True, False)
    assert watch.state['camera_0'] == EXITED and watch.finished


def test_latest_slot_keeps_the_newest_and_counts_the_dropped():
    from tycho_common.latest import LatestSlot
    slot = LatestSlot()
    for item in (1, 2, 3):
        slot.put(item)
    assert slot.take(timeout=0) == 3
    assert slot.take(timeout=0.01) is None
    assert slot.take_dropped() == 2 and slot.take_dropped() == 0


def test_parameters_are_converted_checked_and_named_in_errors():
    import pytest
    from tycho_common.params import Param, ParameterError, positive, read_params
    specs = (Param('rate', 15.0, float, 'frames per second', positive), Param('crop', False, bool, 'mask'),
             Param('count', 3, int, 'robots'))
    assert read_params(specs, lambda name, default: default) == {'rate': 15.0, 'crop': False, 'count': 3}
    given = {'rate': 30, 'crop': 'true', 'count': 5.0}
    assert read_params(specs, lambda name, default: given.get(name, default)) == {'rate': 30.0, 'crop': True, 'count': 5}
    for bad in ({'rate': -1.0}, {'rate': 'fast'}, {'crop': 1}, {'count': 2.5}):
        with pytest.raises(ParameterError, match=list(bad)[0]):
            read_params(specs, lambda name, default: bad.get(name, default))


def test_files_are_replaced_atomically(tmp_path):
    import os
    import pytest
    from tycho_common.files import write_atomically
    path = tmp_path / 'sub' / 'calibration.yaml'
    write_atomically(str(path), 'a: 1\n')
    write_atomically(str(path), 'a: 2\n')
    assert path.read_text() == 'a: 2\n' and oct(os.stat(path).st_mode & 0o777) == '0o644'
    with pytest.raises(TypeError):
        write_atomically(str(path), None)          # a failed write leaves the old file, and no temporary
    assert path.read_text() == 'a: 2\n' and os.listdir(str(tmp_path / 'sub')) == ['calibration.yaml']


def test_problem_log_limits_each_kind_and_the_whole_node_whatever_the_text():
    from tycho_common.logs import ProblemLog
    lines, now = [], [0.0]
    log = ProblemLog(lines.append, period=10.0, budget=3, clock=lambda: now[0])
    log.report('bad length', 'positions has 1 entries')
    log.report('bad length', 'positions has 3 entries')          # same kind: held back
    log.report('bad layout', 'layout is not Tycho\'s')           # another kind: reported
    for k in range(1000):                                         # texts that differ do not open kinds
        log.report('bad layout', 'layout %r is not Tycho\'s' % ('label%x' % k))
    log.report('wrong frame', 'frame x')
    log.report('unknown tag', 'tag 3')                            # over the node's budget of 3
    assert lines == ['positions has 1 entries', 'layout is not Tycho\'s', 'frame x']
    now[0] = 10.0
    log.report('bad length', 'positions has 12 entries')         # the period is over
    assert lines[3:] == ['1002 more problem reports held back in the last 10 s (at most 3 lines per 10 s)',
                         'positions has 12 entries']


def test_guarded_calls_and_the_newest_message_worker_survive_any_exception():
    import threading
    import time
    from tycho_common.latest import LatestSlot, serve_latest
    from tycho_common.logs import ProblemLog, guarded
    lines = []
    problems = ProblemLog(lines.append, period=0.0)

    @guarded(problems, 'node: callback')
    def callback(value):
        return 10 // value
    assert callback(2) == 5 and callback(0) is None
    assert lines[0].startswith('node: callback: unexpected error, input skipped (ZeroDivisionError: ')
    handled, done = [], threading.Event()

    def handle(item):
        if item == 'bad':
            raise ValueError('width 0')
        handled.append(item)
        done.set()
    slot = LatestSlot()
    serve_latest(slot, handle, lambda: False, problems, 'node: image')
    slot.put('bad')
    time.sleep(0.2)
    slot.put('good')
    assert done.wait(5.0) and handled == ['good']
    assert any('ValueError: width 0' in line for line in lines)


def test_cpu_share_pause():
    from tycho_common.latest import cpu_share_pause
    assert cpu_share_pause(0.35, 0.8) == pytest.approx(0.0875)   # 0.35 s of work in 0.4375 s: 80 %
    assert cpu_share_pause(0.35, 1.0) == 0.0


def test_serialized_messages_are_written_as_given_with_rospys_sequence_number():
    import io
    from nav_msgs.msg import Odometry
    from tf2_msgs.msg import TFMessage
    from tycho_common.serialized import serialized_class

    def bytes_of(msg):
        stream = io.BytesIO()
        msg.serialize(stream)
        return stream.getvalue()
    odometry = Odometry(child_frame_id='base_link_4')
    odometry.header.seq, odometry.header.frame_id = 77, 'odom'
    odometry.pose.pose.position.x = 1.5
    given = bytearray(bytes_of(odometry))
    given[:4] = bytes(4)                                          # the seq written as anything
    prebuilt = serialized_class(Odometry)(bytes(given))
    prebuilt.header.seq = 77                                      # as rospy's publisher sets it
    assert bytes_of(prebuilt) == bytes_of(odometry)
    tf = TFMessage()
    as_parts = serialized_class(TFMessage)([bytes_of(tf)[:2], bytes_of(tf)[2:]])
    assert as_parts.header is None and bytes_of(as_parts) == bytes_of(tf)
    cls = serialized_class(Odometry)
    assert (cls._type, cls._md5sum, cls._full_text) == (Odometry._type, Odometry._md5sum, Odometry._full_text)


def test_a_clock_that_goes_back_is_noticed_once():
    from tycho_common.timeline import TimeLine
    line = TimeLine(tolerance=0.5)
    assert [line.went_back(t) for t in (10.0, 10.2, 9.9, 10.3)] == [None] * 4     # threads' jitter
    assert line.went_back(2.0) == 10.3                                            # a second rosbag play
    assert line.went_back(2.1) is None and line.went_back(1.9) is None


def test_the_fusion_engine_starts_afresh_when_told():
    import numpy as np
    from tycho_fusion.config import fusion_config
    from tycho_fusion.engine import FusionEngine
    config = fusion_config({'frequency': 30.0, 'two_d_mode': True,
                            'odom0': 'camera_0/odom', 'odom0_config': [True, True, False, False, False, True] + [False] * 9})
    engine = FusionEngine(config, [3])
    for k in range(10):
        engine.add(0, 3, 100.0 + k / 15.0, 'odom', 1.0, 2.0, 0.0, np.eye(3) * 1e-6)
        engine.tick(100.05 + k / 15.0)
    engine.add(0, 3, 101.0, 'odom', 1.0, 2.0, 0.0, np.eye(3) * 1e-6)
    assert engine.status() == ([3], []) and len(engine._queued) == 1
    engine.reset()
    assert engine.status() == ([], []) and not engine._queued and not len(engine.pending)
    # The new time line is taken from its first frames on, stamps older than the old line's included.
    for k in range(3):
        assert engine.add(0, 3, 5.0 + k / 15.0, 'odom', 1.5, 2.0, 0.0, np.eye(3) * 1e-6) is None
        estimates = engine.tick(5.05 + k / 15.0)
    assert [e.tag_id for e in estimates] == [3] and abs(estimates[0].state[0] - 1.5) < 1e-6


def test_free_memory_goes_back_to_the_kernel_after_an_oversized_message():
    from tycho_common.memory import OversizeTrim
    clock, released = [0.0], []
    trim = OversizeTrim(threshold=100, linger=5.0, period=1.0, release=lambda: released.append(clock[0]),
                        clock=lambda: clock[0])
    for size in (50, 60):
        trim.seen(size)
    assert released == []
    trim.seen(1000)                      # still referenced while it is being handled: nothing yet
    assert released == []
    for _ in range(80):                  # 15 frames a second
        clock[0] += 1 / 15.0
        trim.seen(50)
    assert released[0] == 1 / 15.0 and len(released) in (4, 5) and released[-1] <= 5.0
    assert all(1.0 <= b - a < 1.1 for a, b in zip(released, released[1:]))
