"""cropper_calibration.launch camera:=sim under a virtual X server, driven by xdotool as a person would:
three windows with the live images; clicks draw the polygons and write the three files; Backspace
undoes; a right click with two vertices does not close; in a second run Esc leaves every file
untouched; each launch ends by itself."""
import os
import shutil
import time

import cv2
import numpy as np
import pytest
import yaml

from conftest import WORKSPACE
from ros_helpers import VirtualDisplay, wait_for, wait_for_log

pytestmark = [pytest.mark.integration,
              pytest.mark.skipif(not shutil.which('Xvfb') or not shutil.which('xdotool'), reason='needs Xvfb, xdotool')]
RATIO = 0.3
SHOWN = (486, 366)                 # 1620 × 1220 at RATIO
LINE_BGR = (0, 208, 255)           # tycho_cropper.window.LINE, #ffd000
CLICKS = {0: [(40, 30), (440, 50), (420, 330), (60, 300)],
          1: [(100, 100), (400, 80), (380, 300), (250, 200), (120, 320)],
          2: [(60, 60), (420, 40), (450, 300), (30, 340)]}


def window_of(display, camera, timeout=60.0):
    """(window id, x, y, width, height) of the camera's calibration window once it shows an image."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        try:
            (window,) = display.run('xdotool', 'search', '--name', 'Tycho cropper: %s ' % camera).split()
            fields = dict(line.strip().split(': ', 1) for line in
                          display.run('xdotool', 'getwindowgeometry', window).splitlines()[1:])
            x, y = map(int, fields['Position'].split(' ')[0].split(','))
            width, height = map(int, fields['Geometry'].split('x'))
            if width == SHOWN[0]:          # the canvas has taken the image's size: an image is shown
                return window, x, y, width, height
        except Exception:
            pass
        time.sleep(0.5)
    raise AssertionError('no window with an image for %s within %g s' % (camera, timeout))


def click(display, window, x, y, button=1):
    """Moves the pointer there (waiting until it is) and clicks: X delivers events in order, so the
    window handles them one after the other."""
    display.run('xdotool', 'mousemove', '--window', window, '--sync', str(x), str(y), 'click', str(button))


def key(display, window, name):
    display.run('xdotool', 'windowfocus', '--sync', window)
    display.run('xdotool', 'key', name)


def line_pixels(shot):
    return np.all(np.abs(shot.astype(int) - LINE_BGR) <= 40, axis=2)


def polygon_drawn(shot):
    """Whether the window's image shows the first camera's polygon: its edges in the line colour,
    between the clicked vertices."""
    line = line_pixels(shot)
    (x0, y0), (x1, y1) = CLICKS[0][0], CLICKS[0][1]
    on_edge = [line[int(round(y0 + (y1 - y0) * t)) - 2:int(round(y0 + (y1 - y0) * t)) + 3,
                    int(round(x0 + (x1 - x0) * t)) - 2:int(round(x0 + (x1 - x0) * t)) + 3].any()
               for t in np.linspace(0.2, 0.8, 7)]
    return all(on_edge) and line.sum() > 500


def image_changed(before, after):
    """Whether the image moved between two shots, away from the drawing (robots moving: it is live)."""
    changed = np.abs(before.astype(int) - after.astype(int)).max(axis=2) > 30
    return changed[~line_pixels(before)].sum() > 20


def calibration(launch, display, tmp_path):
    """cropper_calibration.launch camera:=sim on the display; (process, {index: window geometry})."""
    process = launch.start('tycho_launchers', 'cropper_calibration.launch', camera='sim', ratio=RATIO,
                           crop_dir=str(tmp_path), robot_count=10)
    # A window is placed once its first image has given it its size: side by side, none hiding another.
    deadline = time.time() + 60
    while True:
        windows = {i: window_of(display, 'camera_%d' % i) for i in range(3)}
        if len({(x, y) for _, x, y, _, _ in windows.values()}) == 3:
            return process, windows
        assert time.time() < deadline, 'windows not side by side: %s' % windows
        time.sleep(0.5)


def test_clicks_write_the_polygons_esc_writes_nothing_and_the_launch_ends(launch, tmp_path):
    artefacts = os.path.join(WORKSPACE, 'reports', 'test-artefacts')
    os.makedirs(artefacts, exist_ok=True)
    with VirtualDisplay() as display:
        launch.env['DISPLAY'] = display.name
        try:
            process, windows = calibration(launch, display, tmp_path)
            window, wx, wy, width, height = windows[0]
            for x, y in CLICKS[0]:
                click(display, window, x, y)
            # Screenshots until the polygon is drawn, then until the live image has changed.
            shots = []
            shot = os.path.join(artefacts, 'cropper_window_shot.png')

            def window_shot():
                display.screenshot(shot)
                shots.append(cv2.imread(shot)[wy:wy + SHOWN[1], wx:wx + SHOWN[0]])
                return shots[-1]
            wait_for(lambda: polygon_drawn(window_shot()), 30, 'the polygon drawn')
            drawn = shots[-1]
            wait_for(lambda: image_changed(drawn, window_shot()), 30, 'the image to change')
            shots = [drawn, shots[-1]]
            cv2.imwrite(os.path.join(artefacts, 'cropper_window.png'), drawn)
            click(display, window, 5, 5, button=3)

            window = windows[1][0]
            for x, y in CLICKS[1]:
                click(display, window, x, y)
            key(display, window, 'BackSpace')
            key(display, window, 'Return')

            window = windows[2][0]
            for x, y in CLICKS[2][:2]:
                click(display, window, x, y)
            click(display, window, 5, 5, button=3)          # two vertices: says why, stays open
            wait_for_log(process.log_path, 'camera_2: cannot close: a polygon needs at least 3 vertices', 30)
            assert display.run('xdotool', 'search', '--name', 'Tycho cropper: camera_2 ').split() == [window]
            assert process.poll() is None
            for x, y in CLICKS[2][2:]:
                click(display, window, x, y)
            click(display, window, 5, 5, button=3)
            assert process.wait(60) == 0                     # ends by itself
            log = open(process.log_path).read()
            written = {i: (tmp_path / ('camera_%d_cropper.yaml' % i)).read_bytes() for i in range(3)}

            # Again: Esc in every window (one with vertices clicked) leaves every file as it was.
            stamps = {i: (tmp_path / ('camera_%d_cropper.yaml' % i)).stat().st_mtime_ns for i in range(3)}
            process, windows = calibration(launch, display, tmp_path)
            for x, y in CLICKS[0]:
                click(display, windows[0][0], x, y)
            for i in range(3):
                key(display, windows[i][0], 'Escape')
            assert process.wait(60) == 0
            cancelled = open(process.log_path).read()
        finally:
            launch.env.pop('DISPLAY', None)
    for i in range(3):
        path = tmp_path / ('camera_%d_cropper.yaml' % i)
        assert (path.read_bytes(), path.stat().st_mtime_ns) == (written[i], stamps[i])
        assert 'camera_%d: cancelled' % i in cancelled

    # The polygon is drawn on the image: its edges in the line colour, between the clicked vertices …
    assert polygon_drawn(shots[0])
    # … and the image is live: the robots moved between the two screenshots (away from the drawing).
    assert image_changed(shots[0], shots[1]), 'the window shows a frozen image'

    for i in range(3):
        vertices = yaml.safe_load(written[i].decode())
        clicks = CLICKS[i][:4]          # camera 1: the fifth vertex was removed with Backspace
        assert sorted(vertices) == ['point_%d' % k for k in range(4)]
        for k, (x, y) in enumerate(clicks):
            u, v = vertices['point_%d' % k]
            assert abs(u - round(x / RATIO)) <= 1 and abs(v - round(y / RATIO)) <= 1, (i, k, u, v)
    assert 'camera_2: cannot close: a polygon needs at least 3 vertices (it has 2)' in log
    assert 'Cropper calibration done' in log and 'Cropper calibration done' in cancelled
