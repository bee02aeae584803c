"""The ArUco adapter on both OpenCV APIs: this interpreter's OpenCV, and the system python3's
(Debian 12: 4.6, Ubuntu 20.04: 4.2 — the legacy API)."""
import os
import subprocess
import textwrap

import cv2
import numpy as np
import pytest

from tycho_common import aruco

WORKSPACE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SYSTEM_PYTHON = '/usr/bin/python3'

ROUND_TRIP = textwrap.dedent('''
    import numpy as np
    from tycho_common import aruco
    detector = aruco.MarkerDetector()
    assert detector.size == 50
    image = np.full((200, 300), 255, np.uint8)
    image[50:130, 60:140] = aruco.marker_image(detector.dictionary, 23, 80)
    image[60:124, 180:244] = aruco.marker_image(detector.dictionary, 7, 64)
    ids, corners = detector.detect(image)
    order = np.argsort(ids)
    assert ids[order].tolist() == [7, 23], ids
    expected = np.array([[[179.5, 59.5], [243.5, 59.5], [243.5, 123.5], [179.5, 123.5]],
                         [[59.5, 49.5], [139.5, 49.5], [139.5, 129.5], [59.5, 129.5]]])
    assert np.abs(corners[order] - expected).max() < 0.6, corners
    print('api', 'ArucoDetector' if aruco._NEW_API else 'legacy')
''')


def opencv_at_least(version, wanted):
    return tuple(int(v) for v in version.split('.')[:2]) >= wanted


def test_round_trip_on_this_opencv(capsys):
    exec(compile(ROUND_TRIP, 'round_trip', 'exec'), {})
    # OpenCV 4.7 moved detection into cv2.aruco.ArucoDetector: the adapter must have taken that path here.
    expected = 'ArucoDetector' if opencv_at_least(cv2.__version__, (4, 7)) else 'legacy'
    assert capsys.readouterr().out.split() == ['api', expected]


def test_round_trip_on_the_system_opencv():
    probe = subprocess.run([SYSTEM_PYTHON, '-c', 'import cv2; print(hasattr(cv2, "aruco"), cv2.__version__)'],
                           capture_output=True, text=True, env={'PATH': '/usr/bin'})
    if not probe.stdout.startswith('True'):
        pytest.skip('the system python3 has no OpenCV with aruco')
    version = probe.stdout.split()[1]
    env = {'PATH': '/usr/bin', 'PYTHONPATH': os.path.join(WORKSPACE, 'src', 'tycho_common', 'src')}
    result = subprocess.run([SYSTEM_PYTHON, '-c', ROUND_TRIP], capture_output=True, text=True, env=env)
    assert result.returncode == 0, result.stderr
    # Debian 12's 4.6 and Noetic's 4.2: the legacy functions.
    assert result.stdout.split() == ['api', 'ArucoDetector' if opencv_at_least(version, (4, 7)) else 'legacy']


def test_defaults_are_the_originals_five_changes():
    params = aruco.make_detector_parameters()
    assert params.adaptiveThreshWinSizeMax == 9
    assert params.adaptiveThreshWinSizeStep == 2
    assert params.minDistanceToBorder == 0
    assert params.perspectiveRemovePixelPerCell == 5
    assert params.cornerRefinementMethod == cv2.aruco.CORNER_REFINE_SUBPIX
    assert params.adaptiveThreshWinSizeMin == 3 and params.errorCorrectionRate == pytest.approx(0.6)


def test_overrides_are_checked():
    assert aruco.make_detector_parameters({'adaptiveThreshConstant': 5}).adaptiveThreshConstant == 5.0
    assert aruco.make_detector_parameters(
        {'cornerRefinementMethod': 'CORNER_REFINE_NONE'}).cornerRefinementMethod == cv2.aruco.CORNER_REFINE_NONE
    for bad in ({'noSuchField': 1}, {'minDistanceToBorder': 1.5}, {'cornerRefinementMethod': 'SHARPEN'},
                {'detectInvertedMarker': 3}):
        with pytest.raises(ValueError):
            aruco.make_detector_parameters(bad)
    with pytest.raises(ValueError, match='DICT_9X9'):
        aruco.get_dictionary('DICT_9X9')


def test_empty_image_detects_nothing():
    ids, corners = aruco.MarkerDetector().detect(np.zeros((50, 50, 3), np.uint8))
    assert ids.shape == (0,) and corners.shape == (0, 4, 2)
