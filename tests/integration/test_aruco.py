"""The ArUco analysis as a user runs it: the simulated dictionary sheet tracked by the whole pipeline,
bags recorded with aruco_record.launch, `rosrun tycho_aruco aruco_analysis.py`; rates checked against
the simulator's ground truth of which tags each camera saw, and the figures checked."""
import csv
import os
import subprocess

import cv2
import numpy as np
import pytest

from conftest import ARENA_ORIGIN, ORIGIN_ARG
from tycho_aruco.bags import read_bag
from tycho_common.probe import TopicRecorder
from tycho_sim.arena import load_layout
from tycho_sim.evaluation import tags_in_view, truth_by_stamp

pytestmark = pytest.mark.integration
BAGS, SECONDS = 2, 10.0
MEDIAN_BGR = (14, 127, 255)        # matplotlib's C1, the box plots' median lines


def test_rates_from_recorded_bags_match_what_each_camera_saw(ros, launch, rectified_calibration_dir, tmp_path):
    from nav_msgs.msg import Odometry
    from std_msgs.msg import UInt32MultiArray
    bags, output = tmp_path / 'bags', tmp_path / 'analysis'
    bags.mkdir()
    truth = TopicRecorder(ros, {'/sim/epuck_%d/ground_truth' % j: Odometry for j in range(50)})
    frames = TopicRecorder(ros, {'/camera_%d/tracker/positions_stamped' % i: UInt32MultiArray for i in range(3)})
    # The analysis' rates are checked against what the simulator's truth says each camera had in view: on
    # clean images drawn rectified the trackers find every tag in view (through the Bayer mosaic and
    # image_proc they miss ~2 % of camera 0's and 1's, more of camera 2's; test_pipeline.py measures that).
    launch.start('tycho_launchers', 'multi_camera.launch', camera='sim', scenario='dictionary', fusion='none',
                 realism='clean', camera_output='rectified', calibration_dir=rectified_calibration_dir,
                 arena_origin=ORIGIN_ARG, use_sim_time='true', real_time_factor=0.5)
    frames.wait_for_all(120)
    frames.stop()
    for k in range(BAGS):
        recording = launch.start('tycho_launchers', 'aruco_record.launch', duration=SECONDS, output_dir=str(bags),
                                 prefix='dictionary-%d' % k)
        assert recording.wait(SECONDS / 0.5 * 4 + 60) == 0, open(recording.log_path).read()[-2000:]
    truths = truth_by_stamp({j: msgs for j, msgs in enumerate(truth.stop().values())})

    result = subprocess.run(['rosrun', 'tycho_aruco', 'aruco_analysis.py', str(bags), '--output', str(output)],
                            env=launch.env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=300)
    text = result.stdout.decode()
    print(text)
    assert result.returncode == 0
    names = sorted(n for n in os.listdir(str(bags)) if n.endswith('.bag'))    # beside them: the recorders' logs
    assert len(names) == BAGS
    for name in names:
        assert any(line.startswith('[') and name in line and 'frames camera_0' in line and
                   "counted from the recorder's confirmed start" in line for line in text.splitlines())
    rows = list(csv.DictReader(open(str(output / 'epuck_detection_rates.csv'))))

    _, cameras = load_layout()
    worst, compared = 0.0, 0
    for name in names:
        contents = read_bag(str(bags / name))
        for camera in cameras:
            stamps = [ros.Time(0, int(t)) for t in contents.cameras[camera.name].frames]
            known = [truths[s] for s in stamps if s in truths and len(truths[s]) == 50]
            assert len(known) >= 0.95 * len(stamps) and len(stamps) > 50
            expected = np.zeros(50)
            for tags in known:
                for j in tags_in_view(camera, tags, ARENA_ORIGIN):
                    expected[j] += 1
            expected /= len(known)
            found = {int(r['tag']): r for r in rows if r['bag'] == name and r['camera'] == camera.name}
            assert sorted(found) == list(range(50))
            for j in range(50):
                rate = float(found[j]['rate'])
                worst = max(worst, abs(rate - expected[j]))
                compared += 1
                assert abs(rate - expected[j]) <= 0.02, (name, camera.name, j, rate, expected[j])
                if int(found[j]['frames_in_view'] or 0) >= 30:
                    assert float(found[j]['rate_in_view']) >= 0.97, (name, camera.name, j, found[j])
    print('%d rates compared with ground truth: largest difference %.4f' % (compared, worst))

    for stem in names + ['epuck_detection_rates', 'epuck_detection_rates_in_view']:
        for ext in ('.pdf', '.png'):
            assert (output / (stem + ext)).stat().st_size > 1000, stem + ext
    # 50 boxes in each panel of the summary: 50 separate median lines in each half of the figure.
    image = cv2.imread(str(output / 'epuck_detection_rates.png'))
    medians = np.all(np.abs(image.astype(int) - MEDIAN_BGR) <= 30, axis=2).astype(np.uint8)
    half = image.shape[0] // 2
    for panel in (medians[:half], medians[half:]):
        count = cv2.connectedComponents(panel)[0] - 1
        assert count == 50, '%d median lines' % count
