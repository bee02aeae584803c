"""crop:=true on the simulated arena: each tracker tracks only its camera's region of interest (checked
against ground truth), image_cropped is served to whoever asks, an unusable crop file stops that camera
with one clear line until the file is fixed, and the fusion still covers the robots the other cameras
see."""
import os
import time

import cv2
import numpy as np
import pytest

from conftest import ARENA_ORIGIN, ORIGIN_ARG
from ros_helpers import log_lines
from tycho_common.probe import SimClock, TopicRecorder
from tycho_common.crop import CALIBRATION_COMMAND, polygon_yaml
from tycho_sim.arena import load_layout
from tycho_sim.evaluation import tags_usable, truth_by_stamp
from tycho_sim.world import TAG_SIZE, arena_to_world, marker_corners_world

pytestmark = pytest.mark.integration
HERE = os.path.dirname(os.path.abspath(__file__))
ROBOTS = 20
HALF = [(0, 0), (700, 0), (900, 610), (700, 1219), (0, 1219)]          # camera 0: its left part, a pentagon
BEYOND = [(-50, -50), (1700, -50), (1700, 1300), (-50, 1300)]          # camera 2: all of it, clamped
MARGIN = 3.0    # px: a tag this far inside (outside) the polygon is wholly in (out of) the region


def tag_corners_px(camera, pose):
    return camera.project(marker_corners_world(*arena_to_world(*pose, ARENA_ORIGIN), size=TAG_SIZE))


def side_of(polygon, corners):
    """'in', 'out' or 'edge': where the tag's corners are relative to the polygon."""
    contour = np.array(polygon, np.float32).reshape(-1, 1, 2)
    distances = [cv2.pointPolygonTest(contour, (float(x), float(y)), True) for x, y in corners]
    if min(distances) >= MARGIN:
        return 'in'
    if max(distances) <= -MARGIN:
        return 'out'
    return 'edge'


def test_trackers_see_only_their_region_and_a_broken_file_stops_only_its_camera(ros, launch, calibration_dir,
                                                                                 tmp_path):
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import Image
    from std_msgs.msg import UInt32MultiArray
    crop_dir = str(tmp_path)
    (tmp_path / 'camera_0_cropper.yaml').write_text(polygon_yaml(HALF))
    (tmp_path / 'camera_2_cropper.yaml').write_text(polygon_yaml(BEYOND))
    broken = tmp_path / 'camera_1_cropper.yaml'
    broken.write_text('point_0: [10, 10]\npoint_1: [900, 10]\n')                   # two vertices
    topics = {'/sim/epuck_%d/ground_truth' % j: Odometry for j in range(ROBOTS)}
    topics.update({'/camera_%d/tracker/positions_stamped' % i: UInt32MultiArray for i in range(3)})
    topics.update({'/epuck_%d/odometry/filtered' % j: Odometry for j in range(ROBOTS)})
    recorder = TopicRecorder(ros, topics)
    clock = SimClock(ros)
    started = time.time()
    process = launch.start('tycho_launchers', 'multi_camera.launch', camera='sim', fusion='builtin', crop='true',
                           crop_dir=crop_dir, calibration_dir=calibration_dir, arena_origin=ORIGIN_ARG,
                           robot_count=ROBOTS, seed=5, use_sim_time='true', real_time_factor=0.5)
    try:
        recorder.wait_until(lambda m: m['/camera_0/tracker/positions_stamped'] and
                            m['/camera_2/tracker/positions_stamped'], 120, 'cameras 0 and 2')
        cropped = TopicRecorder(ros, {'/camera_0/image_cropped': Image})       # on demand of a consumer
        cropped.wait_until(lambda m: len(m['/camera_0/image_cropped']) >= 2, 30, 'image_cropped of camera 0')
        cropped_images = cropped.stop()['/camera_0/image_cropped']
        recorder.clear()
        clock.sleep(10.0, timeout=60)
        recorded = recorder.snapshot()
        lines, wall = log_lines(process.log_path), time.time() - started
        # The file fixed while running: camera 1 tracks again within a few seconds.
        broken.write_text(polygon_yaml(BEYOND))
        fixed_at = clock.now()
        recorder.wait_until(lambda m: any(f.data[0] + f.data[1] * 1e-9 > fixed_at
                                          for f in m['/camera_1/tracker/positions_stamped']), 30,
                            'camera 1 once its crop file is fixed')
    finally:
        recorder.stop()
        clock.stop()

    truths = truth_by_stamp({j: recorded['/sim/epuck_%d/ground_truth' % j] for j in range(ROBOTS)})
    _, cameras = load_layout()
    camera_0 = cameras[0]
    counts = {'in': 0, 'found': 0, 'out': 0, 'ghost': 0}
    for frame in recorded['/camera_0/tracker/positions_stamped']:
        stamp = ros.Time(frame.data[0], frame.data[1])
        if stamp not in truths:
            continue
        reported = set(frame.data[2::9])
        for tag_id, pose in truths[stamp].items():
            corners = tag_corners_px(camera_0, pose)
            if not camera_0.sees(corners):
                continue
            side = side_of(HALF, corners)
            if side == 'in':
                counts['in'] += 1
                counts['found'] += tag_id in reported
            elif side == 'out':
                counts['out'] += 1
                counts['ghost'] += tag_id in reported
    print('camera 0 cropped: %(found)d of %(in)d tags inside reported, %(ghost)d of %(out)d outside' % counts)
    assert counts['in'] > 100 and counts['out'] > 100
    # The region holds the left edge of camera 0's image, where the lens compresses the arena most and
    # the rectified image is blurriest: the detector misses more there than elsewhere (98 % over the view).
    assert counts['found'] >= 0.93 * counts['in'] and counts['ghost'] == 0

    # image_cropped: bgr8, the input's stamp, black outside the polygon and not inside.
    image = np.frombuffer(cropped_images[-1].data, np.uint8).reshape(1220, 1620, 3)
    assert cropped_images[-1].encoding == 'bgr8' and cropped_images[-1].header.frame_id
    assert not image[:, 1000:].any() and image[100:1100, 50:650].mean() > 30

    # Camera 1's two-vertex file: no positions while it was broken, and one line naming it and the fix.
    assert not recorded['/camera_1/tracker/positions_stamped']
    named = [line for line in lines if str(broken) in line and 'at least 3 vertices' in line]
    assert named and all(CALIBRATION_COMMAND in line for line in named), named
    assert len(named) <= 2 + wall / 10.0, '%d lines in %.0f s' % (len(named), wall)     # rate-limited
    assert any('camera_2_cropper.yaml' in line and 'moved to its edge' in line for line in lines)
    assert not [line for line in lines if 'Traceback' in line or 'unexpected error' in line]

    # The fusion still has every robot that camera 2's tracker finds (its crop file takes in its whole
    # image), over the last 2 s: each one it reported is fused. (A robot that stopped dead where the
    # detector misses its tag in every frame is not found: camera 2 must find nearly all it could.)
    last = max(truths)
    recent = [stamp for stamp in truths if (last - stamp).to_sec() <= 2.0]
    seen_by_2 = set.intersection(*[tags_usable(cameras[2], truths[stamp], ARENA_ORIGIN) for stamp in recent])
    found_by_2 = {int(j) for frame in recorded['/camera_2/tracker/positions_stamped']
                  if 0.5 <= (last - ros.Time(frame.data[0], frame.data[1])).to_sec() <= 2.0
                  for j in frame.data[2::9]} & seen_by_2
    fused = {j for j in range(ROBOTS) if any((last - m.header.stamp).to_sec() <= 2.0
                                             for m in recorded['/epuck_%d/odometry/filtered' % j])}
    print('robots camera 2 could see: %s; found: %s; fused: %s' % (sorted(seen_by_2), sorted(found_by_2), sorted(fused)))
    assert seen_by_2 and len(found_by_2) >= 0.9 * len(seen_by_2) and found_by_2 <= fused


def hostile_crop_files():
    """The crop files that once cost a tracker a minute and 400 MB, or ended it with a traceback."""
    return [
        ('200 000 vertices, 5 MB', ''.join('point_%d : [%d, %d]\n' % (k, k % 1600, k // 1600) for k in range(200000)),
         'larger than 64 kB'),
        ('a 401-digit coordinate', 'point_0: [%s, 2]\npoint_1: [150, 3]\npoint_2: [90, 110]\n' % ('9' * 401),
         'point_0 must be [x, y]'),
        ('lists nested 20 000 deep', 'point_0: %s1%s\n' % ('[' * 20000, ']' * 20000), 'deeper than 8 levels'),
        ('1 500 vertices', ''.join('point_%d : [%d, %d]\n' % (k, k % 150, k % 97) for k in range(1500)),
         '1500 vertices (at most 1000)'),
    ]


def test_large_or_deep_crop_files_are_refused_at_start_and_reload(ros, launch, tmp_path):
    from std_msgs.msg import UInt32MultiArray
    from ros_helpers import memory_mb, node_pid, publish_until, wait_for_log
    from test_hostile_input import marker_image_message
    from sensor_msgs.msg import Image
    path = tmp_path / 'camera_0_cropper.yaml'
    files = hostile_crop_files()
    path.write_text(files[0][1])
    recorder = TopicRecorder(ros, {'/camera_0/tracker/positions_stamped': UInt32MultiArray})
    images = ros.Publisher('/camera_0/camera/image_rect', Image, queue_size=2)
    process = launch.start(None, os.path.join(HERE, 'launch', 'cropped_tracker.launch'), crop_dir=str(tmp_path))

    def frame():
        msg = marker_image_message(ros)
        msg.header.stamp = ros.Time.now()
        return msg
    wait_for_log(process.log_path, 'markers on /camera_0/camera/image_rect', 60)
    tracker = node_pid(ros, '/camera_0/tracker')
    for k, (name, text, says) in enumerate(files):
        if k:
            path.write_text(text)                          # read again within a second
        publish_until(images, frame, lambda: any(str(path) in line and says in line
                                                 for line in log_lines(process.log_path)), 30, name)
        assert not recorder.get('/camera_0/tracker/positions_stamped'), name
    path.write_text(polygon_yaml([(0, 0), (159, 0), (159, 119), (0, 119)]))
    publish_until(images, frame, lambda: any(23 in m.data[2::9] for m in recorder.get('/camera_0/tracker/positions_stamped')),
                  30, 'positions once the file is fixed')
    lines = log_lines(process.log_path)
    peak = memory_mb(tracker, 'VmHWM')
    print('tracker with hostile crop files: peak RSS %.0f MB, now %.0f MB' % (peak, memory_mb(tracker)))
    assert peak < 250
    assert not [line for line in lines if 'Traceback' in line or 'unexpected error' in line]
    for name, _, says in files:
        named = [line for line in lines if says in line]
        assert 1 <= len(named) <= 4, (name, named)          # tracker and cropper, once each per kind
    wait_for_log(process.log_path, 'cropper: ' + 'crop file %s' % path, 5)
