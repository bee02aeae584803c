"""A simulated run recorded to a video file (multi_camera.launch video_dir:=…) and tracked again from
that file through image_publisher and image_proc (camera:=video): the same detections, frame by frame."""
import os

import cv2
import numpy as np
import pytest
import rospkg

from ros_helpers import wait_for
from tycho_common.positions import frame_of_message
from tycho_common.probe import TopicRecorder
from tycho_common.processes import stop_group

pytestmark = pytest.mark.integration
CORNERS = '/camera_2/tracker/marker_corners'
FRAMES = 90
# Live, the tracker reads image_proc's grey image of the Bayer frame; from the video, image_proc's grey
# image of the debayered colour frame: the two differ by one grey level here and there (rounding), which
# moves the corners of these small markers by up to ~0.15 px and now and then tips a marginal tag.
CORNER_TOLERANCE = 0.25   # px
MARGINAL_TAGS = 1         # per frame, found in one and not the other


def detections(recorded):
    """[(ids tuple, corners (n, 4, 2))] of each tracker frame, markers sorted by ID."""
    out = []
    for msg in recorded:
        frame = frame_of_message(msg)[0]
        order = np.argsort(frame.ids, kind='stable')
        out.append((tuple(frame.ids[order].tolist()), frame.corners[order]))
    return out


def same(a, b):
    """Whether two frames' detections (detections()) are the same but for rounding."""
    (ids_a, corners_a), (ids_b, corners_b) = a, b
    common = sorted(set(ids_a) & set(ids_b))
    if len(set(ids_a) ^ set(ids_b)) > MARGINAL_TAGS or len(common) < 0.8 * max(len(ids_a), len(ids_b)):
        return False
    pick_a = [ids_a.index(i) for i in common]
    pick_b = [ids_b.index(i) for i in common]
    return not common or np.abs(corners_a[pick_a] - corners_b[pick_b]).max() <= CORNER_TOLERANCE


def test_a_video_of_a_simulated_run_tracks_as_the_run(ros, launch, calibration_dir, tmp_path):
    from tycho_msgs.msg import MarkerCorners
    video_dir = str(tmp_path)
    common = dict(fusion='none', search='full', calibration_dir=calibration_dir, robot_count=12, seed=4)
    recorder = TopicRecorder(ros, {CORNERS: MarkerCorners})
    # Camera 2's pipeline alone, slow, for its video writer (FFV1 of 1620 × 1220 colour frames) to keep
    # most frames.
    live = launch.start('tycho_launchers', 'multi_camera.launch', camera='sim', video_dir=video_dir, cameras='camera_2',
                        use_sim_time='true', real_time_factor=0.3, **common)
    recorder.wait_until(lambda m: len(m[CORNERS]) >= FRAMES, 240, '%d frames tracked live' % FRAMES)
    stop_group(live)
    live_frames = detections(recorder.stop()[CORNERS])
    video = os.path.join(video_dir, 'camera_2.mkv')
    wait_for(lambda: os.path.exists(video), 30, 'the video file')
    assert sum(len(ids) for ids, _ in live_frames) > 5 * len(live_frames)

    # A video plays on the wall clock (its frames are stamped when image_publisher sends them).
    ros.delete_param('/use_sim_time')
    recorder = TopicRecorder(ros, {CORNERS: MarkerCorners})
    # Played at a third of its frame rate, so that a busy machine's tracker keeps up with every frame.
    launch.start('tycho_launchers', 'multi_camera.launch', camera='video', videos=',,' + video, video_fps=5,
                 camera_info_dir=os.path.join(rospkg.RosPack().get_path('tycho_sim'), 'config'), **common)
    # image_publisher plays the file in a loop: twice the live run's frames cover it once at least.
    recorder.wait_until(lambda m: len(m[CORNERS]) >= 2 * len(live_frames), 240, 'the video tracked')
    video_frames = detections(recorder.stop()[CORNERS])
    matched = [any(same(v, f) for f in live_frames) for v in video_frames]
    print('%d live frames, %d video frames tracked, %d of them the same as a live frame'
          % (len(live_frames), len(video_frames), sum(matched)))
    assert sum(matched) >= 0.95 * len(video_frames)
    # Most live frames come back: not those sent before the writer had subscribed, nor those at the
    # start of each loop, while image_proc starts again (image_publisher sends one empty image at the end
    # of the file, on which image_proc aborts; camera_source.launch respawns it).
    found = [any(same(f, v) for v in video_frames) for f in live_frames]
    written = int(cv2.VideoCapture(video).get(cv2.CAP_PROP_FRAME_COUNT))
    print('%d of the live frames tracked from the video, which holds %d frames' % (sum(found), written))
    assert written >= 0.3 * len(live_frames) and sum(found) >= 0.5 * min(written, len(live_frames))
