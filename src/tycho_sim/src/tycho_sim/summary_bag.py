"""A summary bag of a simulated experiment without images (no rendering, so minutes of experiment in
seconds), for the re-processing's tests and benchmark: per camera of the arena description its
tracker/marker_corners at 15 fps — the true corners of every tag it sees whole, with the trackers'
corner noise, stamped at the capture time and recorded `latency` (and up to 10 ms) later —, camera/camera_info and the
calibration a perfect board calibration gives (latched, at the start); with `images`, two 60 kB
compressed images a second per camera, the size the recorder's are; with `video`, a video bag of
`video_camera`'s images too, rendered (rectified, the default image effects) as the recorder's video
bag holds them (image_rect_color). Nothing is fused: re-processing the bag makes the fused poses.
The ground truth at every frame comes back."""
import collections

import numpy as np

from tycho_common.arena import transformer_calibration_name
from tycho_sim.arena import calibration_values, load_layout
from tycho_sim.render import PRESETS, CameraRenderer
from tycho_sim.world import build_scene

CORNER_NOISE = 0.15     # px, standard deviation of a tracked corner (the simulated default preset)
RATE = 15.0             # frames a second
Truth = collections.namedtuple('Truth', 'stamps poses')
Truth.__doc__ = """stamps (k,) s; poses {tag id: (k, 3) x, y, yaw in the arena frame}."""


def _latched(msg, topic):
    return {'topic': topic, 'type': msg._type, 'md5sum': msg._md5sum, 'message_definition': msg._full_text,
            'callerid': '/transformer', 'latching': '1'}


def write_summary_bag(path, seconds, robots=20, seed=0, arena_origin=(0.0, 0.0, 0.0), latency=0.05,
                      images=False, start=100.0, video=None, video_camera='camera_2'):
    """Writes the bag at `path` (and the video bag at `video`); Truth of every frame. Calibration files
    of its cameras: calibration_values."""
    import contextlib
    import genpy
    import rosbag
    import yaml
    from sensor_msgs.msg import CameraInfo, CompressedImage, Image
    from tycho_msgs.msg import CalibrationFile, MarkerCorners
    area_size, cameras = load_layout()
    scene = build_scene('robots', area_size, list(range(robots)), seed, arena_origin, cameras)
    rng = np.random.default_rng(seed + 7)
    image = CompressedImage(format='bgr8; jpeg compressed bgr8',
                            data=bytes(rng.integers(0, 256, 60000, np.uint8))) if images else None
    stamps, poses = [], collections.defaultdict(list)
    filmed = next(k for k, camera in enumerate(cameras) if camera.name == video_camera) if video else None
    renderer = CameraRenderer(cameras[filmed], PRESETS['default'], seed, output='rectified') if video else None
    with rosbag.Bag(path, 'w') as bag, (rosbag.Bag(video, 'w') if video else contextlib.nullcontext()) as video_bag:
        at = genpy.Time.from_sec(start)
        for camera in cameras:
            message = CalibrationFile(path='/simulated/' + transformer_calibration_name(camera.name),
                                      yaml=yaml.safe_dump(calibration_values(camera, arena_origin),
                                                          default_flow_style=None))
            message.header.stamp = at
            topic = '/%s/calibration' % camera.name
            bag.write(topic, message, at, connection_header=_latched(message, topic))
        for frame in range(int(round(seconds * RATE))):
            if frame:
                scene.step(1.0 / RATE)
            stamp = genpy.Time.from_sec(start + frame / RATE)
            truth = scene.ground_truth(cameras)
            stamps.append(stamp.to_sec())
            for tag in truth:
                poses[tag.tag_id].append((tag.x, tag.y, tag.yaw))
            for camera in cameras:
                seen = [t for t in truth if camera.name in t.corners]
                corners = np.array([t.corners[camera.name] for t in seen], np.float64).reshape(-1, 8)
                corners += rng.normal(0.0, CORNER_NOISE, corners.shape)
                message = MarkerCorners(width=camera.width, height=camera.height, ids=[t.tag_id for t in seen],
                                        corners=corners.ravel().tolist())
                message.header.stamp, message.header.frame_id = stamp, camera.name
                received = genpy.Time.from_sec(start + frame / RATE + latency + rng.uniform(0.0, 0.01))
                bag.write('/%s/tracker/marker_corners' % camera.name, message, received)
                info = CameraInfo(width=camera.width, height=camera.height, P=list(camera.info['P']))
                info.header = message.header
                bag.write('/%s/camera/camera_info' % camera.name, info, stamp)
                if renderer is not None and camera is cameras[filmed]:
                    picture = renderer.render(scene, frame)
                    filmed_image = Image(height=camera.height, width=camera.width, encoding='bgr8', step=camera.width * 3,
                                         data=picture.tobytes())
                    filmed_image.header = message.header
                    video_bag.write('/%s/camera/image_rect_color' % camera.name, filmed_image, stamp)
                if image is not None and frame % int(RATE / 2) == 0:
                    image.header = message.header
                    bag.write('/%s/camera/image_rect_color/compressed' % camera.name, image, received)
    return Truth(np.array(stamps), {tag: np.array(rows) for tag, rows in poses.items()})

