"""The supervisor's bookkeeping: done by alive=false or by the calibrator exiting."""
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
