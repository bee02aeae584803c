"""Knowing the system is healthy: /diagnostics follows a camera that goes and comes back, and robots that
no camera sees; the terminal status view lists the cameras and the robots; RViz, with the shipped
configuration under a virtual X server, shows the camera images and the robots where they are."""
import colorsys
import glob
import os
import pty
import shutil
import subprocess
import time

import numpy as np
import pytest

from conftest import ORIGIN_ARG, WORKSPACE
from ros_helpers import VirtualDisplay
from tycho_common.probe import SimClock, TopicRecorder

pytestmark = pytest.mark.integration
ROBOTS = 10
# On simulated time at half of real time: a two-core machine that runs the three pipelines, the fusion
# and the simulator at real time is nearly full, and a busier one would drop camera images (ERROR on
# /diagnostics, rightly). RViz renders in software under Xvfb, a core of its own.
SLOW = {'use_sim_time': 'true', 'real_time_factor': 0.5}


def summary(msg):
    """(stamp s, [(name, hardware id, level, message, {key: value})]) of a DiagnosticArray."""
    return msg.header.stamp.to_sec(), [(s.name, s.hardware_id, s.level, s.message, {kv.key: kv.value for kv in s.values})
                                       for s in msg.status]


def levels(recorded, node_suffix, hardware_id):
    """[(stamp, level, values)] of one node's status."""
    return [(stamp, level, values) for stamp, statuses in recorded for name, hw, level, _, values in statuses
            if name.split(':')[0].endswith(node_suffix.lstrip('/')) and hw == hardware_id]


def screen_lines(output):
    """The non-empty lines a terminal program wrote, its screen clears taken as line breaks."""
    text = output.decode('utf-8', 'replace').replace('\x1b[H\x1b[2J', '\n')
    return [line for line in text.splitlines() if line.strip()]


def read_terminal(command, env, done, timeout):
    """The lines `command` writes to a pseudo-terminal (as over ssh) until done(lines) holds; the lines
    so far, whether or not it came to hold within `timeout` s."""
    import select
    master, slave = pty.openpty()
    process = subprocess.Popen(command, stdin=slave, stdout=slave, stderr=slave, env=env, start_new_session=True)
    os.close(slave)
    output, deadline = b'', time.time() + timeout
    try:
        while time.time() < deadline and not done(screen_lines(output)):
            try:
                if select.select([master], [], [], 0.2)[0]:
                    output += os.read(master, 65536)
            except OSError:
                break
    finally:
        process.terminate()
        process.wait(10)
        os.close(master)
    return screen_lines(output)


def test_diagnostics_status_view_and_stale_robots(ros, launch, calibration_dir):
    from diagnostic_msgs.msg import DiagnosticArray
    from sensor_msgs.msg import CameraInfo
    from visualization_msgs.msg import MarkerArray
    recorder = TopicRecorder(ros, {'/diagnostics': DiagnosticArray}, keep=summary)
    infos = TopicRecorder(ros, {'/camera_2/camera/camera_info': CameraInfo}, keep=lambda m: m.header.stamp.to_sec())
    clock = SimClock(ros)
    # Simulated seconds: camera 2 off from 20 to 30, then every camera off from 40 to 50.
    outages = '[[2,20,30],[0,40,50],[1,40,50],[2,40,50]]'
    launch.start('tycho_launchers', 'multi_camera.launch', camera='sim', fusion='builtin', robot_count=ROBOTS,
                 last_tag=ROBOTS - 1, calibration_dir=calibration_dir, arena_origin=ORIGIN_ARG,
                 camera_outages=outages, **SLOW)
    try:
        recorder.wait_until(lambda m: any(levels(m['/diagnostics'], '/fusion', 'fusion')), 120, 'fusion diagnostics')
        # The status view, in a pseudo-terminal as over ssh.
        def all_ok(lines):
            return (all(any(line.startswith(camera + '  OK') for line in lines)
                        for camera in ('camera_0', 'camera_1', 'camera_2'))
                    and any(line.startswith('robots') and '%d tracked' % ROBOTS in line for line in lines))
        lines = read_terminal(['rosrun', 'tycho_monitor', 'status'], launch.env, all_ok, 60.0)
        print('\n'.join(lines[-5:]))
        assert all_ok(lines)
        markers = TopicRecorder(ros, {'/tycho/markers': MarkerArray},
                                keep=lambda m: (clock.now(), [mk.text for mk in m.markers if mk.ns == 'labels']))
        clock.wait_until(56.0, timeout=56.0 / 0.5 * 2 + 60)
        recorded, stamps, drawn = recorder.stop(), infos.stop(), markers.stop()
    finally:
        clock.stop()
    stamps = sorted(stamps['/camera_2/camera/camera_info'])
    (off, on), (off_all, on_all) = [(a, b) for a, b in zip(stamps, stamps[1:]) if b - a > 1.0]
    camera_2 = levels(recorded['/diagnostics'], '/tracker', 'camera_2')
    error_at = min(t for t, level, _ in camera_2 if level == 2 and t > off)
    cleared_at = min(t for t, level, _ in camera_2 if level < 2 and t > on)
    ok_at = min(t for t, level, _ in camera_2 if level == 0 and t > on)
    print('camera 2 off at %.2f: ERROR at %.2f; back at %.2f: no ERROR from %.2f, OK at %.2f (simulated s)'
          % (off, error_at, on, cleared_at, ok_at))
    # While it finds every robot again the tracker may lag (WARN: latency, dropped frames) for as long as
    # the machine needs; OK well before every camera goes off.
    assert error_at - off <= 2.0 and cleared_at - on <= 2.0 and ok_at < off_all - 2.0
    # Back for good: no ERROR until every camera goes off (a loaded machine may drop frames: WARN).
    errors = [(t, values) for t, level, values in camera_2 if level == 2 and on + 2.0 < t < off_all]
    assert not errors, errors
    fusion = levels(recorded['/diagnostics'], '/fusion', 'fusion')
    stale = [(t, int(values['stale'])) for t, _, values in fusion if off_all < t < on_all]
    assert any(count == ROBOTS for _, count in stale), stale
    stale_at = min(t for t, count in stale if count == ROBOTS)
    print('every camera off at %.2f: %d robots stale at %.2f' % (off_all, ROBOTS, stale_at))
    labels = [text for t, texts in drawn['/tycho/markers'] if off_all + 2.0 < t < on_all for text in texts]
    assert labels and all(text.endswith('(stale)') for text in labels)


def hue_near(pixels_bgr, hue, tolerance=0.06):
    """Which pixels (k, 3 BGR uint8) are saturated and of about `hue` (0 … 1)."""
    b, g, r = (pixels_bgr[:, k] / 255.0 for k in range(3))
    hsv = np.array([colorsys.rgb_to_hsv(*rgb) for rgb in zip(r, g, b)]).reshape(-1, 3)
    distance = np.abs((hsv[:, 0] - hue + 0.5) % 1.0 - 0.5)
    return (distance < tolerance) & (hsv[:, 1] > 0.4) & (hsv[:, 2] > 0.3)


def rviz_scene(image, where):
    """(heights of the bands of camera image in RViz's left dock, for each robot the pixels of its
    colour around where it is) in a screenshot of RViz with the shipped config; `where`: {tag: (x, y)}."""
    from tycho_monitor.scene import robot_colour
    # The three image panels (RViz docks them on the left): bands of camera image, mostly mid grey
    # (the floor), not RViz's white and black "No Image".
    left = image[60:700, 5:330].astype(int)
    grey = (left.min(axis=2) > 40) & (left.max(axis=2) < 215) & (left.max(axis=2) - left.min(axis=2) < 40)
    rows = grey.mean(axis=1) > 0.5
    bands, start = [], None
    for y, filled in enumerate(list(rows) + [False]):
        if filled and start is None:
            start = y
        elif not filled and start is not None:
            bands.append(y - start)
            start = None
    # The 3D view: its background (48, 48, 48) spans the render panel; top-down, 220 px per metre.
    # (The camera images have pixels of that grey too: the panel is where most of a row or column is.)
    background = np.all(image == 48, axis=2)
    xs, ys = np.nonzero(background.mean(axis=0) > 0.5)[0], np.nonzero(background.mean(axis=1) > 0.5)[0]
    if not len(xs) or not len(ys):
        return bands, [0] * len(where)
    cx, cy = (xs.min() + xs.max()) / 2.0, (ys.min() + ys.max()) / 2.0
    found = []
    for j, (x, y) in where.items():
        u, v = int(round(cx + 220 * x)), int(round(cy - 220 * y))
        patch = image[max(0, v - 14):v + 15, max(0, u - 14):u + 15].reshape(-1, 3)
        hue = colorsys.rgb_to_hsv(robot_colour(j).r, robot_colour(j).g, robot_colour(j).b)[0]
        found.append(int(hue_near(patch, hue).sum()))
    return bands, found


def scene_complete(bands, found):
    return sum(1 for height in bands if height >= 30) >= 3 and sum(count >= 20 for count in found) >= ROBOTS - 1


def rviz_windows(display):
    """The ids of RViz's visible windows on `display` (none: it has not started, or it died)."""
    try:
        return display.run('xdotool', 'search', '--onlyvisible', '--class', 'rviz').split()
    except subprocess.CalledProcessError:      # xdotool says "none" by its exit status
        return []


def logs_mentioning_rviz(ros_home, since):
    """The last lines of every log under `ros_home` written since `since` that mentions RViz."""
    out = []
    for path in glob.glob(os.path.join(ros_home, '**', '*.log'), recursive=True):
        if os.path.getmtime(path) >= since:
            with open(path, errors='replace') as stream:
                lines = stream.readlines()
            if any('rviz' in line for line in lines):
                out.append('--- end of %s\n%s' % (path, ''.join(lines[-25:])))
    return '\n'.join(out) or '(no log mentions rviz)'


def rviz_session(ros, launch, calibration_dir, display, shot):
    """(screenshot, bands, found, whether RViz's window was up) of one launch with RViz: screenshots
    until RViz shows the images and every robot where the fusion last put it, or 120 s."""
    import cv2
    from nav_msgs.msg import Odometry
    fused = TopicRecorder(ros, {'/epuck_%d/odometry/filtered' % j: Odometry for j in range(ROBOTS)},
                          keep=lambda m: (m.pose.pose.position.x, m.pose.pose.position.y))
    launch.env['DISPLAY'] = display.name
    try:
        launch.start('tycho_launchers', 'multi_camera.launch', camera='sim', fusion='builtin', robot_count=ROBOTS,
                     last_tag=ROBOTS - 1, calibration_dir=calibration_dir, arena_origin=ORIGIN_ARG, rviz='true', **SLOW)
        fused.wait_until(lambda m: all(m.values()), 120, 'fused output')
        deadline, window = time.time() + 120, False
        while True:
            where = {j: msgs[-1] for j, msgs in enumerate(fused.snapshot().values())}
            display.screenshot(shot)
            image = cv2.imread(shot)
            bands, found = rviz_scene(image, where)
            window = window or bool(rviz_windows(display))
            if scene_complete(bands, found) or time.time() > deadline:
                return image, bands, found, window
    finally:
        fused.stop()
        launch.env.pop('DISPLAY', None)
        launch.stop_all()       # before the display goes


@pytest.mark.skipif(not shutil.which('Xvfb') or not shutil.which('rviz'), reason='needs Xvfb and rviz')
def test_rviz_shows_the_cameras_and_the_robots_where_they_are(ros, launch, calibration_dir, ros_home):
    artefacts = os.path.join(WORKSPACE, 'reports', 'test-artefacts')
    os.makedirs(artefacts, exist_ok=True)
    shot = os.path.join(artefacts, 'rviz.png')
    with VirtualDisplay() as display:
        started = time.time()
        image, bands, found, window = rviz_session(ros, launch, calibration_dir, display, shot)
        if not window:
            # RViz itself never showed a window (under Xvfb's software GL it once stayed dark for 120 s on
            # a loaded CI machine and was gone without unregistering): what it said, then once more.
            print('RViz showed no window in 120 s; starting it again. %s' % logs_mentioning_rviz(ros_home, started))
            started = time.time()
            image, bands, found, window = rviz_session(ros, launch, calibration_dir, display, shot)
        if not window:
            print(logs_mentioning_rviz(ros_home, started))
    assert image is not None and image.shape[:2] == (1080, 1920)
    print('image bands (rows of camera image) in the left dock: %s' % bands)
    print('pixels of each robot\'s colour around its projected pose: %s (screenshot %s)' % (found, shot))
    assert sum(1 for height in bands if height >= 30) >= 3
    assert sum(count >= 20 for count in found) >= ROBOTS - 1
