"""Re-processing of a recorded experiment (reprocess.launch, `rosrun tycho_recorder reprocess`): the
transformers and the built-in fusion run again, without ROS, on what a summary bag holds of the
trackers' output, with the calibration that was in force or with corrected files, and a new summary
bag is written beside the old one.

Read from the bag, for every camera of the arena description: tracker/marker_corners (sub-pixel
corners; tracker/positions_stamped, whole pixels, where a bag has no marker_corners),
camera/camera_info (the image size), calibration (the calibration in force, and when it changed) and
epuck_<j>/odom (when the live transformer published each frame's poses: when the fusion received
them); and when the fused poses were recorded (the phase of the fusion's ticks).

Replayed as the live system ran it: each camera's frames go through tycho_transformer.transformer in
their recorded order, the transformer's clock at each frame its recording time; the frames' poses
go to the fusion (tycho_fusion's engine and intake, as its node) at its ticks, each frame at the
first tick at or after the time the live fusion received it. Where the live fusion took a frame a
tick later or earlier than that, or left out a camera the consistency monitor had in ERROR (not
recorded), the re-fused pose differs by what one frame changes.

The new bag holds every message of the old one but those made again — /epuck_<j>/odometry/filtered,
/<camera>/epuck_<j>/odom, /<camera>/tag_poses, /<camera>/view and /<camera>/calibration — and the new
ones, each at the time the live system would have recorded it: fused poses at their tick, a camera's
poses when its frame reached the fusion, the calibration and view from when they were in force.
"""
import collections
import heapq
import math
import os
import time

import numpy as np
import yaml

from tycho_common.bags import CALIBRATION_TOPIC, CAMERA_POSE_TOPIC, FUSED_TOPIC
from tycho_common.checks import StampCheck
from tycho_common.odometry import tag_poses_message, view_message
from tycho_common.positions import CORNERS_TOPIC, POSITIONS_TOPIC, MalformedPositions, frame_of_message
from tycho_fusion.config import FusionConfigError, camera_inputs, frames_topic, fusion_config
from tycho_fusion.engine import FusionEngine
from tycho_fusion.intake import CameraViews, fuse_tick
from tycho_fusion.output import fused_odometry_bytes
from tycho_fusion.serialise import ODOMETRY_DOUBLES, odometry_bytes_batch
from tycho_transformer.calibration import calibration_file, read_calibration_file
from tycho_transformer.transform import CalibrationError
from tycho_transformer.transformer import FrameTransformer, camera_geometry, keys_in_force

FUSIONS = ('builtin',)
MADE_AGAIN = (FUSED_TOPIC, CAMERA_POSE_TOPIC, CALIBRATION_TOPIC)
_MADE_AGAIN_SUFFIXES = ('/tag_poses', '/view')
ODOMETRY, CORNERS, POSITIONS = 'nav_msgs/Odometry', 'tycho_msgs/MarkerCorners', 'std_msgs/UInt32MultiArray'
LATCHED = {'latching': '1'}


class ReprocessError(ValueError):
    """A bag or calibration that cannot be re-processed; the text says why and what to do."""


Calibration = collections.namedtuple('Calibration', 'time path values')
Calibration.__doc__ = """A calibration a camera's transformer used from `time` (s, the bag's clock):
the file's path, its keys in force."""
Frame = collections.namedtuple('Frame', 'received stamp_ns message')
CameraInput = collections.namedtuple('CameraInput', 'name frames calibrations image_size arrivals subpixel')
CameraInput.__doc__ = """What the bag holds of one camera: frames [Frame] in recorded order; the
calibrations recorded [Calibration]; the image size (camera_info's, or None); arrivals {stamp ns:
when the live transformer's first pose of that frame was recorded}; subpixel (marker_corners, not
positions_stamped)."""


def output_path(bag, given=''):
    """Where the new bag goes: `given`, or STEM-reprocessed.bag beside `bag` (-2, -3, … when taken).
    Never `bag` itself, nor a file that exists."""
    if given:
        if os.path.abspath(given) == os.path.abspath(bag):
            raise ReprocessError('output %s is the bag being re-processed: give another name' % given)
        if os.path.exists(given):
            raise ReprocessError('output %s exists: give another name (nothing is written over)' % given)
        return given
    stem = bag[:-len('.bag')] if bag.endswith('.bag') else bag
    path, n = stem + '-reprocessed.bag', 1
    while os.path.exists(path) or os.path.exists(path + '.active'):
        n += 1
        path = '%s-reprocessed-%d.bag' % (stem, n)
    return path


def _stamp_ns(data):
    """The header stamp (ns) of a serialised message that starts with a std_msgs/Header."""
    secs, nsecs = np.frombuffer(data, '<u4', 2, 4)
    return int(secs) * 1000000000 + int(nsecs)


def read_cameras(bag, names):
    """[CameraInput] of the cameras `names` from an open rosbag.Bag; ReprocessError for a camera whose
    tracker output is not in it."""
    topics = bag.get_type_and_topic_info().topics
    inputs = []
    for name in names:
        corners, positions = '/%s/%s' % (name, CORNERS_TOPIC), '/%s/%s' % (name, POSITIONS_TOPIC)
        if corners in topics and topics[corners].msg_type == CORNERS:
            tracker, subpixel = corners, True
        elif positions in topics and topics[positions].msg_type == POSITIONS:
            tracker, subpixel = positions, False
        else:
            raise ReprocessError('the bag has no tracker output of %s (%s or %s): record with the recorder\'s default '
                                 'summary topics, or give the arena description the experiment ran with'
                                 % (name, corners, positions))
        frames = [Frame(t.to_sec(), _message_stamp_ns(msg), msg) for _, msg, t in bag.read_messages(topics=[tracker])]
        calibrations = [Calibration(t.to_sec(), msg.path, yaml.safe_load(msg.yaml) or {})
                        for _, msg, t in bag.read_messages(topics=['/%s/calibration' % name])]
        image_size = None
        for _, msg, _ in bag.read_messages(topics=['/%s/camera/camera_info' % name]):
            image_size = (msg.width, msg.height)
            break
        odometry = [t for t, entry in topics.items() if entry.msg_type == ODOMETRY
                    and CAMERA_POSE_TOPIC.match(t) and CAMERA_POSE_TOPIC.match(t).group(1) == name]
        arrivals = {}
        for _, raw, t in (bag.read_messages(topics=odometry, raw=True) if odometry else ()):
            stamp, received = _stamp_ns(raw[1]), t.to_sec()
            if received > arrivals.get(stamp, -math.inf):
                arrivals[stamp] = received
        inputs.append(CameraInput(name, frames, calibrations, image_size, arrivals, subpixel))
    return inputs


def _message_stamp_ns(msg):
    if hasattr(msg, 'header'):
        return msg.header.stamp.to_nsec()
    data = msg.data
    return int(data[0]) * 1000000000 + int(data[1]) if len(data) >= 2 else 0


def tick_times(received, period, start, end):
    """The times (s) of the fusion's ticks from `start` to `end`: where the live fusion's outputs were
    recorded (each tick's outputs together, just after it; `received` their times), and in between,
    wherever no output tells, every `period` on from the tick before."""
    recorded = np.unique(np.asarray(received, np.float64))
    if len(recorded):
        recorded = recorded[np.concatenate([[True], np.diff(recorded) > period / 3.0])]   # one per tick
    ticks, last = [], None
    for known in list(recorded[(recorded >= start - period) & (recorded <= end)]) + [math.inf]:
        time_ = start if last is None else last + period
        while time_ < min(known - period / 2.0, end + period / 2.0):
            ticks.append(time_)
            time_ += period
        if known == math.inf:
            break
        ticks.append(float(known))
        last = float(known)
    return np.array(ticks)


def calibrations_of(camera, directory, use_camera_pose, bag_path):
    """[Calibration] a camera's transformer is to use: its file in `directory`, or (empty directory)
    those recorded in the bag. ReprocessError when there is none."""
    if directory:
        path = calibration_file('/' + camera.name, directory)
        values, source = read_calibration_file(path)
        if not values:
            raise ReprocessError('%s: no calibration of %s: %s' % (bag_path, camera.name, source))
        start = camera.calibrations[0].time if camera.calibrations else -math.inf
        return [Calibration(start, os.path.abspath(path), keys_in_force(values, {}, use_camera_pose))]
    if not camera.calibrations:
        raise ReprocessError('%s has no calibration of %s (/%s/calibration, recorded since Tycho\'s summary bags '
                             'keep it): give calibration_dir, the directory of its %s_transformer.yaml'
                             % (bag_path, camera.name, camera.name, camera.name))
    return camera.calibrations


Transformed = collections.namedtuple('Transformed', 'poses calibrations problems held')
Transformed.__doc__ = """A camera's frames transformed: poses [(arrival, stamp ns, TagPoses,
covariance 36)] of the frames with poses, in arrival order; calibrations [(time, Calibration,
CameraGeometry)] in force; problems {kind: (count, an example)}; held (poses held back)."""


def transform_camera(camera, calibrations, params):
    """Transformed of one camera's recorded frames with its calibrations (params: the transformer's,
    tycho_transformer.transformer.TRANSFORMER_PARAMS read)."""
    geometries = []
    for calibration in calibrations:
        try:
            geometries.append((calibration.time, calibration, camera_geometry(calibration.values, calibration.path,
                                                                              params)))
        except CalibrationError as error:
            raise ReprocessError('%s: %s' % (camera.name, error))
    transformer = FrameTransformer(params, geometries[0][2])
    stamps = StampCheck.from_params(params, simulated=True)
    image_size = camera.image_size or (params['image_width'], params['image_height'])
    # A frame without a live pose (none confirmed then) arrives after the usual delay of the camera.
    delays = [camera.arrivals[f.stamp_ns] - f.received for f in camera.frames if f.stamp_ns in camera.arrivals]
    delay = float(np.median(delays)) if delays else 0.0
    problems, held, out, which = {}, 0, [], 0

    def report(kind, text):
        count, example = problems.get(kind, (0, text))
        problems[kind] = (count + 1, example)

    for frame in camera.frames:
        while which + 1 < len(geometries) and geometries[which + 1][0] <= frame.received:
            which += 1
        transformer.geometry = geometries[which][2]
        try:
            decoded, frame_size = frame_of_message(frame.message)
        except MalformedPositions as error:
            report(error.kind, str(error))
            continue
        problem = stamps.problem(decoded.secs, decoded.nsecs, frame.received, 'transformer ' + camera.name)
        if problem:
            report(*problem)
            continue
        poses, frame_held, frame_problems = transformer.poses(decoded, frame_size or image_size)
        held += frame_held
        for problem in frame_problems:
            report(*problem)
        if poses:
            arrival = camera.arrivals.get(frame.stamp_ns, frame.received + delay)
            geometry = transformer.geometry
            message = tag_poses_message(_time(decoded.secs, decoded.nsecs), 'odom', poses, geometry.planar)
            out.append((arrival, frame.stamp_ns, message, geometry.covariance))
    out.sort(key=lambda item: item[0])
    return Transformed(out, geometries, problems, held)


def _time(secs, nsecs=None):
    import genpy
    if nsecs is None:
        return genpy.Time.from_sec(secs)
    return genpy.Time(secs, nsecs)


def camera_odometry_bytes(message, covariance):
    """The serialised /<camera>/epuck_<j>/odom messages of one frame's TagPoses, as the transformer
    publishes them (tycho_common.odometry.planar_odometry: the pose, its covariance, no twist)."""
    body = np.zeros((len(message.tags), ODOMETRY_DOUBLES))
    yaw = np.array([t.yaw for t in message.tags])
    body[:, 0], body[:, 1] = [t.x for t in message.tags], [t.y for t in message.tags]
    body[:, 5], body[:, 6] = np.sin(yaw / 2.0), np.cos(yaw / 2.0)
    body[:, 7:43] = covariance
    stamp = message.header.stamp
    return odometry_bytes_batch([(stamp.secs, stamp.nsecs, message.header.frame_id, 'base_link_%d' % t.id)
                                 for t in message.tags], body)


def fusion_of(settings, params, names):
    """(FusionConfig, FusionEngine) of robot_localization-style `settings` with one input per camera of
    `names`, and the fusion's own params (tycho_fusion.config.FUSION_PARAMS read)."""
    try:
        config = fusion_config(camera_inputs(settings, names))
    except FusionConfigError as error:
        raise ReprocessError('fusion configuration: %s' % error)
    return config, FusionEngine.from_params(config, params)


def fused_messages(config, engine, params, cameras, transformed, image_sizes, recorded, end, problems):
    """Yields (time, topic, serialised Odometry) of the fused poses, tick after tick until `end` (ticks
    where the live fusion's outputs were `recorded`: tick_times), as the fusion node computes them from
    the transformed cameras' frames; what it refuses is counted in `problems` {kind: (count, an
    example)}. Every frame is fused; ticks start at the first frame's arrival."""
    period = 1.0 / config.frequency
    names = [frames_topic(sensor.topic) for sensor in config.sensors]
    sensor_of = {name.strip('/').split('/')[0]: k for k, name in enumerate(names)}
    views = CameraViews(len(names), config.world_frame, params['view_margin'])
    stamps = StampCheck.from_params(params, simulated=True)
    events = []     # (time, order, sensor, TagPoses or a view outline)
    for index, (camera, done) in enumerate(zip(cameras, transformed)):
        sensor = sensor_of[camera.name]
        for time_, _, geometry in done.calibrations:
            outline = geometry.camera.view(image_sizes[index])
            events.append((time_, 0, sensor, view_message(_time(max(time_, 0.0)), 'odom', outline)))
        events += [(arrival, 1, sensor, message) for arrival, _, message, _ in done.poses]
    events.sort(key=lambda event: (event[0], event[1]))
    if not any(event[1] == 1 for event in events):
        return
    first = next(event[0] for event in events if event[1] == 1)
    position = 0
    ticks = tick_times(recorded, period, first, max(end, events[-1][0]))
    for tick in ticks:
        due = []
        while position < len(events) and events[position][0] <= tick:
            _, kind, sensor, message = events[position]
            if kind == 0:
                views.update(sensor, message, 'view of ' + names[sensor])
            else:
                due.append((sensor, message))
            position += 1
        estimates, tick_problems = fuse_tick(engine, due, tick, stamps, views, names)
        for kind, text in tick_problems:
            count, example = problems.get(kind, (0, text))
            problems[kind] = (count + 1, example)
        if estimates:
            for estimate, data in zip(estimates, fused_odometry_bytes(config, estimates)):
                yield tick, '/epuck_%d/odometry/filtered' % estimate.tag_id, data


def made_again(topic):
    return any(pattern.match(topic) for pattern in MADE_AGAIN) or topic.endswith(_MADE_AGAIN_SUFFIXES)


Summary = collections.namedtuple('Summary', 'output frames fused problems seconds')


def reprocess(bag_path, names, transformer_params, fusion_settings, fusion_params, calibration_dir='', output='',
              progress=None):
    """Re-processes the summary bag at `bag_path` for the cameras `names` (the arena description's, in
    its order); writes the new bag (output_path) through BAG.active, renamed when complete. Summary:
    its path, frames per camera, fused poses written, problems {camera or 'fusion': {kind: (count,
    example)}}, seconds taken. ReprocessError for what cannot be done."""
    import genpy
    import rosbag
    from nav_msgs.msg import Odometry
    from tycho_msgs.msg import CalibrationFile
    began = time.monotonic()
    say = progress or (lambda text: None)
    if not os.path.isfile(bag_path):
        raise ReprocessError('%s: no such bag' % bag_path)
    target = output_path(bag_path, output)
    try:
        source = rosbag.Bag(bag_path)
    except (rosbag.ROSBagException, OSError) as error:
        raise ReprocessError('%s: not a readable bag (%s); a .bag.active file must be reindexed first' % (bag_path, error))
    with source:
        cameras = read_cameras(source, names)
        end = source.get_end_time()
        topics = source.get_type_and_topic_info().topics
        fused_topics = [t for t in topics if FUSED_TOPIC.match(t)]
        fused_times = [t.to_sec() for _, _, t in source.read_messages(topics=fused_topics, raw=True)] \
            if fused_topics else []
        say('read %s: %s' % (bag_path, ', '.join('%s %d frames' % (c.name, len(c.frames)) for c in cameras)))
        transformed = []
        for camera in cameras:
            chosen = calibrations_of(camera, calibration_dir, transformer_params['use_camera_pose'], bag_path)
            params = dict(transformer_params, subpixel_corners=camera.subpixel)
            transformed.append(transform_camera(camera, chosen, params))
            say('%s: %d frames transformed with %s' % (camera.name, len(camera.frames), chosen[-1].path))
        config, engine = fusion_of(fusion_settings, fusion_params, names)
        image_sizes = [c.image_size or (transformer_params['image_width'], transformer_params['image_height'])
                       for c in cameras]
        fusion_problems = {}
        written = 0
        fused = ((t, topic, (ODOMETRY, data, Odometry._md5sum, None, Odometry), None, None) for t, topic, data in
                 fused_messages(config, engine, fusion_params, cameras, transformed, image_sizes, fused_times, end,
                                fusion_problems))
        new = heapq.merge(_calibration_messages(cameras, transformed, CalibrationFile, image_sizes), fused,
                          *[_pose_messages(camera.name, done, Odometry) for camera, done in zip(cameras, transformed)],
                          key=lambda item: item[0])
        old = ((t.to_sec(), topic, raw, header, t) for topic, raw, t, header in
               source.read_messages(raw=True, return_connection_header=True) if not made_again(topic))
        partial = target + '.active'
        try:
            with rosbag.Bag(partial, 'w') as out:
                for item in heapq.merge(old, new, key=lambda item: item[0]):
                    seconds, topic, raw, header, stamp = item
                    out.write(topic, raw, stamp if stamp is not None else _bag_time(seconds, genpy), raw=True,
                              connection_header=header)
                    written += topic.startswith('/epuck_')
            os.replace(partial, target)
        finally:
            if os.path.exists(partial):
                os.remove(partial)
    problems = {c.name: t.problems for c, t in zip(cameras, transformed) if t.problems}
    if fusion_problems:
        problems['fusion'] = fusion_problems
    return Summary(target, {c.name: len(c.frames) for c in cameras}, written, problems, time.monotonic() - began)


def _bag_time(seconds, genpy):
    return genpy.Time.from_sec(max(seconds, 0.0))


def _raw(msg):
    """rosbag's raw form of a message."""
    import io
    buffer = io.BytesIO()
    msg.serialize(buffer)
    return msg._type, buffer.getvalue(), msg._md5sum, None, type(msg)


def _calibration_messages(cameras, transformed, calibration_class, image_sizes):
    """(time, topic, raw message, connection header, None) of every camera's calibration and view, each
    latched, in time order."""
    items = []
    for camera, done, size in zip(cameras, transformed, image_sizes):
        for time_, calibration, geometry in done.calibrations:
            stamp = _time(max(time_, 0.0))
            message = calibration_class(path=calibration.path, yaml=yaml.safe_dump(calibration.values,
                                                                                  default_flow_style=None))
            message.header.stamp = stamp
            view = view_message(stamp, 'odom', geometry.camera.view(size))
            for topic, msg in (('/%s/calibration' % camera.name, message), ('/%s/view' % camera.name, view)):
                header = dict(LATCHED, topic=topic, type=msg._type, md5sum=msg._md5sum,
                              message_definition=msg._full_text, callerid='/reprocess')
                items.append((max(time_, 0.0), topic, _raw(msg), header, None))
    return sorted(items, key=lambda item: item[0])


def _pose_messages(name, done, odometry):
    """(time, topic, raw message, None, None) of a camera's poses (/<name>/epuck_<j>/odom), in arrival
    order."""
    for arrival, _, message, covariance in done.poses:
        for tag, data in zip(message.tags, camera_odometry_bytes(message, covariance)):
            yield arrival, '/%s/epuck_%d/odom' % (name, tag.id), (ODOMETRY, data, odometry._md5sum, None, odometry), \
                None, None
