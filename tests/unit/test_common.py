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
