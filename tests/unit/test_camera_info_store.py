"""tycho_sim.camera.CameraInfoStore: what a simulated camera publishes as its camera_info and how it
keeps a calibration it is given (camera_calibration's COMMIT through set_camera_info)."""
import os

import pytest

from tycho_sim.arena import load_layout
from tycho_sim.camera import CalibrationFileError, CameraInfoStore, camera_info_problem, load_camera_info


@pytest.fixture
def camera():
    return load_layout()[1][0]


def calibration(camera, **changes):
    return dict(camera.info, camera_name='whatever', **changes)


def test_without_a_directory_the_lens_truth_is_published_and_calibrations_refused(camera):
    store = CameraInfoStore(camera)
    assert store.info == camera.info and store.calibrated
    ok, status = store.store(calibration(camera))
    assert not ok and 'camera_info_dir' in status


def test_a_camera_without_a_file_is_uncalibrated_then_keeps_what_it_is_given(camera, tmp_path):
    store = CameraInfoStore(camera, str(tmp_path))
    assert not store.calibrated and store.info['K'] == [0.0] * 9
    given = calibration(camera, K=[1190.0, 0, 800.0, 0, 1191.0, 600.0, 0, 0, 1])
    ok, status = store.store(given)
    assert ok, status
    path = os.path.join(str(tmp_path), '%s_calibration.yaml' % camera.name)
    assert store.info['K'] == given['K'] and store.info['camera_name'] == camera.name
    assert load_camera_info(path) == store.info
    assert sorted(os.listdir(str(tmp_path))) == [os.path.basename(path)]    # no temporary file left
    # The next start publishes it.
    assert CameraInfoStore(camera, str(tmp_path)).info == store.info


@pytest.mark.parametrize('changes, text', [
    (dict(width=640), '640'),
    (dict(K=[0.0] * 9), 'focal'),
    (dict(K=[float('nan')] * 9), 'finite'),
    (dict(D=[0.1, 0.2]), 'plumb_bob has 5'),
    (dict(P=[1.0] * 9), '12'),
])
def test_unusable_calibrations_are_refused_and_nothing_is_written(camera, tmp_path, changes, text):
    assert text in camera_info_problem(calibration(camera, **changes), camera.width, camera.height)
    store = CameraInfoStore(camera, str(tmp_path))
    ok, status = store.store(calibration(camera, **changes))
    assert not ok and text in status and os.listdir(str(tmp_path)) == []
    assert not store.calibrated


def test_a_broken_file_is_named(camera, tmp_path):
    (tmp_path / ('%s_calibration.yaml' % camera.name)).write_text('camera_matrix: [1, 2')
    with pytest.raises(CalibrationFileError, match='calibration'):
        CameraInfoStore(camera, str(tmp_path))
