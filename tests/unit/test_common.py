"""tycho_common: the supervisor's bookkeeping and the newest-message slot."""
from tycho_common.supervisor import DONE, EXITED, CalibrationWatch


def test_done_when_every_camera_reports_false_or_exits():
    watch = CalibrationWatch(['camera_0', 'camera_1'])
    assert not watch.finished
    watch.on_presence('camera_0', False)          # not started yet: still waiting
    assert not watch.finished
    watch.on_alive('camera_0', True)
    watch.on_presence('camera_1', True)
    watch.on_alive('camera_0', False)
    assert watch.state['camera_0'] == DONE and not watch.finished
    watch.on_presence('camera_1', False)          # its final alive=false was lost
    assert watch.state['camera_1'] == EXITED and watch.finished
    watch.on_alive('camera_1', True)              # a stale message changes nothing
    assert watch.finished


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


def test_problem_log_limits_each_kind_of_problem_separately():
    from tycho_common.logs import ProblemLog
    lines, now = [], [0.0]
    log = ProblemLog(lines.append, period=10.0, clock=lambda: now[0])
    log.report('positions has 1 entries')
    log.report('positions has 3 entries')          # same kind: held back
    log.report('layout is not Tycho\'s')           # another kind: reported
    now[0] = 10.0
    log.report('positions has 12 entries')         # the period is over
    assert lines == ['positions has 1 entries', 'layout is not Tycho\'s', 'positions has 12 entries']
