"""Intrinsic calibration as the report describes it, for real: ROS's cameracalibrator.py (its OpenCV
window on a virtual screen) watches the simulated checkerboard tour through camera 0's lens; synthetic
clicks press CALIBRATE once the button lights up, then COMMIT, which stores the result through the
simulated camera's set_camera_info; the committed intrinsics are compared with the simulator's lens."""
import os
import subprocess

import cv2
import numpy as np
import pytest
import roslib.packages

from ros_helpers import VirtualDisplay, wait_for
from tycho_sim.arena import CONFIG_DIR
from tycho_sim.camera import load_camera_info
from tycho_sim.lens import Lens

pytestmark = pytest.mark.integration
WORKSPACE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
# cameracalibrator.py draws its buttons on the right of the downscaled image, 100 px wide: CALIBRATE
# rows 180–280, COMMIT rows 380–480; enabled, a (155, 155, 80) BGR disc, disabled (224, 224, 224).
ENABLED_BGR = (155, 155, 80)
CALIBRATE_ROW, COMMIT_ROW = 230, 430
# The window needs an OpenCV with a GUI: the system's Python and OpenCV, not the workspace's
# virtual environment (whose OpenCV is headless).
SYSTEM_PYTHON = '/usr/bin/python3'
SAMPLES = 40
# The board's inner corners come no closer than ~60 px to the image's edges: a calibration is known where
# the board went. Distortion is checked inside a border of 5 % of the image.
BORDER = 0.05


def panel(shot):
    """(left, top, scale) on the screen of the calibrator's button panel: the columns that are pure
    white (its background) from top to bottom of the tallest white region, 100 image pixels wide."""
    white = np.all(shot == 255, axis=2)
    columns = white.sum(axis=0)
    tallest = columns.max()
    if tallest < 100:
        return None
    strip = np.flatnonzero(columns >= 0.8 * tallest)
    left, right = strip.min(), strip.max()
    rows = np.flatnonzero(white[:, left:right + 1].any(axis=1))
    top, bottom = rows.min(), rows.max()
    # The panel spans the whole display's height, max(480, image rows) = 481 rows for 1620 × 1220.
    return left, top, (bottom - top + 1) / 481.0


def button(shot, row):
    """(screen x, y, enabled) of the button centred on image row `row`, or None without a panel."""
    found = panel(shot)
    if found is None:
        return None
    left, top, scale = found
    x, y = int(round(left + 50 * scale)), int(round(top + row * scale))
    enabled = np.all(np.abs(shot[y, x].astype(int) - ENABLED_BGR) <= 12)
    return x, y, bool(enabled)


def samples_in(log_path):
    with open(log_path) as stream:
        return stream.read().count('*** Added sample')


def wait_window(display, timeout=120.0):
    """The calibrator's window ("display") once it is mapped."""
    found = []

    def search():
        try:
            found[:] = display.run('xdotool', 'search', '--onlyvisible', '--name', '^display$').split()
        except subprocess.CalledProcessError:     # none yet
            return False
        return bool(found)
    wait_for(search, timeout, "cameracalibrator's window")
    return found[0]


def test_cameracalibrator_calibrates_camera_0_and_commits_to_the_simulated_camera(ros, launch, tmp_path):
    artefacts = os.path.join(WORKSPACE, 'reports', 'test-artefacts')
    os.makedirs(artefacts, exist_ok=True)
    info_dir = tmp_path / 'camera_info'
    info_dir.mkdir()
    # Camera 0 draws each checkerboard frame in about 0.3 s: 0.15 of real time (2.25 frames a second).
    launch.start('tycho_launchers', 'sim_arena.launch', scenario='checkerboard', checkerboard_camera='camera_0',
                 camera_info_dir=str(info_dir), real_time_factor=0.15)
    # cameracalibrator.py gives up at once if the camera's set_camera_info is not there within 5 s.
    ros.wait_for_service('/camera_0/camera/set_camera_info', 60)
    (calibrator,) = roslib.packages.find_node('camera_calibration', 'cameracalibrator.py')
    log_path = str(tmp_path / 'cameracalibrator.log')
    with VirtualDisplay() as display, open(log_path, 'w') as log:
        env = dict(launch.env, DISPLAY=display.name)
        # --k-coefficients 3: this wide-angle lens needs k3, which cameracalibrator fixes at 0 by default.
        process = subprocess.Popen([SYSTEM_PYTHON, calibrator, '--size', '8x6', '--square', '0.108', '-k', '3',
                                    'image:=/camera_0/camera/image_raw', 'camera:=/camera_0/camera'],
                                   env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        shot_path = os.path.join(artefacts, 'cameracalibrator.png')

        def shot():
            display.screenshot(shot_path)
            return cv2.imread(shot_path)

        def logged(text):
            with open(log_path) as stream:
                return text in stream.read()

        try:
            window = wait_window(display)
            # Large on the screen: the image (and its buttons) scale with the window.
            display.run('xdotool', 'windowsize', '--sync', window, '1500', '1000')
            # The window shows the tour; CALIBRATE lights up once the samples cover the view (or 40), but
            # as a careful person does, go on until SAMPLES views are in.
            wait_for(lambda: (button(shot(), CALIBRATE_ROW) or (0, 0, False))[2], 600, 'CALIBRATE enabled')
            wait_for(lambda: samples_in(log_path) >= SAMPLES, 600, '%d samples' % SAMPLES)
            cv2.imwrite(os.path.join(artefacts, 'cameracalibrator_ready.png'), cv2.imread(shot_path))
            x, y, _ = button(cv2.imread(shot_path), CALIBRATE_ROW)
            display.run('xdotool', 'mousemove', '--sync', str(x), str(y), 'click', '1')
            wait_for(lambda: logged('**** Calibrating ****'), 60, 'the calibration to start')
            wait_for(lambda: (button(shot(), COMMIT_ROW) or (0, 0, False))[2], 600, 'COMMIT enabled')
            cv2.imwrite(os.path.join(artefacts, 'cameracalibrator_calibrated.png'), cv2.imread(shot_path))
            x, y, _ = button(cv2.imread(shot_path), COMMIT_ROW)
            display.run('xdotool', 'mousemove', '--sync', str(x), str(y), 'click', '1')
            # COMMIT ends cameracalibrator once set_camera_info has answered success.
            process.wait(120)
        finally:
            if process.poll() is None:
                process.kill()
                process.wait(10)
    samples = samples_in(log_path)
    print('cameracalibrator: %d samples' % samples)
    committed = load_camera_info(str(info_dir / 'camera_0_calibration.yaml'))
    truth = load_camera_info(os.path.join(CONFIG_DIR, 'camera_0_calibration.yaml'))
    K, true_K = np.reshape(committed['K'], (3, 3)), np.reshape(truth['K'], (3, 3))
    focal = np.abs(np.diag(K)[:2] / np.diag(true_K)[:2] - 1)
    centre = np.abs(K[:2, 2] - true_K[:2, 2])
    # Distortion: a grid of raw pixels rectified with the committed lens, against the same pixels rectified
    # with the true lens. Rectified images are pinhole images: any pinhole change between the two (the
    # focal lengths and principal point above) is a homography, which the transformer calibration takes
    # up; what is left after the best homography is the distortion left in the image.
    lens, true_lens = (Lens(c['K'], c['D'], (c['width'], c['height'])) for c in (committed, truth))
    width, height = truth['width'], truth['height']
    raw = np.stack(np.meshgrid(np.linspace(BORDER * width, (1 - BORDER) * width, 40),
                               np.linspace(BORDER * height, (1 - BORDER) * height, 30)), -1).reshape(-1, 2)
    rectified, true_rectified = lens.ideal_from_raw(raw), true_lens.ideal_from_raw(raw)
    homography, _ = cv2.findHomography(true_rectified, rectified, 0)
    mapped = cv2.perspectiveTransform(true_rectified.reshape(-1, 1, 2), homography).reshape(-1, 2)
    misplaced = np.hypot(*(mapped - rectified).T)
    print('committed K %s D %s; focal lengths off by %.3f %% / %.3f %%, principal point by %.2f / %.2f px, '
          'rectified points (but for a homography) by %.3f px at most'
          % (np.round(committed['K'], 2), np.round(committed['D'], 4), 100 * focal[0], 100 * focal[1],
             centre[0], centre[1], misplaced.max()))
    assert samples >= SAMPLES
    assert focal.max() <= 0.005 and centre.max() <= 2.0
    assert misplaced.max() <= 0.3
    assert committed['width'] == 1620 and committed['height'] == 1220 and committed['distortion_model'] == 'plumb_bob'
