"""Re-processing of a recorded experiment (reprocess.launch, `rosrun tycho_recorder reprocess`): the
transformers and the built-in fusion run again, without ROS, on what a summary bag holds of the
trackers' output, with the calibration that was in force or with corrected files, and a new summary
bag is written beside the old one.

Read from the bag, for every camera of the arena description: tracker/marker_corners (sub-pixel
corners; tracker/positions_stamped, whole pixels, where a bag has no marker_corners),
camera/camera_info (the image size) and calibration (the calibration in force, and when it
changed); and the built-in fusion's record of its ticks, /fusion/ticks: when it ticked and which
frames it took at each tick.

Replayed as the live system ran it: each camera's frames go through tycho_transformer.transformer in
their recorded order, the transformer's clock at each frame its recording time; the frames' poses
go to the fusion (tycho_fusion's engine and intake, as its node) at the ticks recorded, each frame at
the tick that took it live — the same poses come out, with the same calibration. A frame the record
does not list (the fusion left its camera out as inconsistent, or it had no poses then) is fused at
the first tick after it reached the fusion. A bag without the record (recorded by an older Tycho, or
with fusion robot_localization) has its ticks estimated from when the fused poses were recorded and
its frames' arrivals from when each camera's poses (epuck_<j>/odom) were: a frame the live fusion
took a tick later or earlier than that differs by what one frame changes.

With the experiment's video bag, the cameras whose images it holds are tracked again from them (the
tracker node's MarkerTracker on every image of the summary bag's span) instead of reading their
recorded frames.

The new bag holds every message of the old one but those made again — /epuck_<j>/odometry/filtered,
/fusion/ticks, /<camera>/epuck_<j>/odom, /<camera>/tag_poses, /<camera>/view, /<camera>/calibration,
and a re-tracked camera's tracker outputs — and the new ones, each at the time the live system would
have recorded it: fused poses and ticks at their tick, a camera's poses when its frame reached the
fusion, the calibration and view from when they were in force.
"""
import collections
import concurrent.futures
import heapq
import io
import math
import multiprocessing
import os
import re
import shutil
import tempfile
import time

import numpy as np
import yaml

from tycho_common.bags import CALIBRATION_TOPIC, CAMERA_POSE_TOPIC, FUSED_TOPIC, TICKS_TOPIC, VIDEO_IMAGES
from tycho_common.checks import StampCheck
from tycho_common.odometry import tag_poses_message, view_message
from tycho_common.positions import CORNERS_TOPIC, POSITIONS_TOPIC, MalformedPositions, frame_of_message
from tycho_fusion.config import FusionConfigError, camera_inputs, frames_topic, fusion_config
from tycho_fusion.engine import FusionEngine
from tycho_fusion.intake import CameraViews, fuse_tick
from tycho_fusion.output import fused_odometry_bytes, split_stamps
from tycho_fusion.serialise import ODOMETRY_DOUBLES, odometry_bytes_batch
from tycho_transformer.calibration import calibration_file, read_calibration_file
from tycho_transformer.transform import CalibrationError, pose_covariance
from tycho_transformer.transformer import FrameTransformer, camera_geometry, keys_in_force

FUSIONS = ('builtin', 'robot_localization')
FUSION_TICK, IMAGE = 'tycho_msgs/FusionTick', 'sensor_msgs/Image'
MADE_AGAIN = (FUSED_TOPIC, CAMERA_POSE_TOPIC, CALIBRATION_TOPIC, re.compile('^%s$' % TICKS_TOPIC))
_MADE_AGAIN_SUFFIXES = ('/tag_poses', '/view')
ODOMETRY, CORNERS, POSITIONS = 'nav_msgs/Odometry', 'tycho_msgs/MarkerCorners', 'std_msgs/UInt32MultiArray'
LATCHED = {'latching': '1', 'callerid': '/reprocess'}
BATCH = 512        # fused poses sent at once from the fusion's process to the writing one


class ReprocessError(ValueError):
    """A bag or calibration that cannot be re-processed; the text says why and what to do."""


Calibration = collections.namedtuple('Calibration', 'time path values')
Calibration.__doc__ = """A calibration a camera's transformer used from `time` (s, the bag's clock):
the file's path, its keys in force."""
Frame = collections.namedtuple('Frame', 'received stamp_ns message')
CameraInput = collections.namedtuple('CameraInput', 'name frames calibrations image_size arrivals taken subpixel')
CameraInput.__doc__ = """What the bag holds of one camera: frames [Frame] in recorded order; the
calibrations recorded [Calibration]; the image size (camera_info's, or None); arrivals {stamp ns:
when the frame reached the fusion: its tick, or when the live transformer's last pose of it was
recorded}; taken {stamp ns: the index of the recorded tick that took it}; subpixel (marker_corners,
not positions_stamped)."""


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


def _message_stamp_ns(msg):
    if hasattr(msg, 'header'):
        return msg.header.stamp.to_nsec()
    data = msg.data
    return int(data[0]) * 1000000000 + int(data[1]) if len(data) >= 2 else 0


def tracker_topic(topics, name):
    """(the topic of camera `name`'s tracker output in a bag of `topics` {topic: info}, whether it is
    the sub-pixel one); ReprocessError when the bag has neither."""
    corners, positions = '/%s/%s' % (name, CORNERS_TOPIC), '/%s/%s' % (name, POSITIONS_TOPIC)
    if corners in topics and topics[corners].msg_type == CORNERS:
        return corners, True
    if positions in topics and topics[positions].msg_type == POSITIONS:
        return positions, False
    raise ReprocessError('the bag has no tracker output of %s (%s or %s): record with the recorder\'s default summary '
                         'topics, or give the arena description the experiment ran with' % (name, corners, positions))


def read_camera(bag, name, ticks=(), taken=None, frames=None):
    """The CameraInput of camera `name` from an open rosbag.Bag; `ticks` and `taken` {stamp ns: tick
    index}: the fusion's record of when it took the camera's frames (read_ticks); without it, when
    they reached the fusion is estimated. `frames`: the camera's tracker frames [Frame] when they do
    not come from the bag (re-tracked: retracked_frames)."""
    topics = bag.get_type_and_topic_info().topics
    subpixel = True
    if frames is None:
        tracker, subpixel = tracker_topic(topics, name)
        frames = [Frame(t.to_sec(), _message_stamp_ns(msg), msg) for _, msg, t in bag.read_messages(topics=[tracker])]
    calibrations = [Calibration(t.to_sec(), msg.path, yaml.safe_load(msg.yaml) or {})
                    for _, msg, t in bag.read_messages(topics=['/%s/calibration' % name])]
    image_size = next(((msg.width, msg.height) for _, msg, _ in
                       bag.read_messages(topics=['/%s/camera/camera_info' % name])), None)
    odometry = [t for t, entry in topics.items()
                if entry.msg_type == ODOMETRY and CAMERA_POSE_TOPIC.match(t) and CAMERA_POSE_TOPIC.match(t).group(1) == name]
    arrivals = {}
    # The transformer sends a frame's poses one after another, then the frame to the fusion.
    for _, raw, t in (bag.read_messages(topics=odometry, raw=True) if odometry and not taken else ()):
        stamp, received = _stamp_ns(raw[1]), t.to_sec()
        if received > arrivals.get(stamp, -math.inf):
            arrivals[stamp] = received
    taken = taken or {}
    arrivals.update((stamp, ticks[index]) for stamp, index in taken.items())
    return CameraInput(name, frames, calibrations, image_size, arrivals, taken, subpixel)


def video_cameras(bag_path, names):
    """The cameras of `names` whose images (VIDEO_IMAGES) the video bag at `bag_path` holds;
    ReprocessError for a bag that is not there or holds none."""
    import rosbag
    if not os.path.isfile(bag_path):
        raise ReprocessError('video bag %s: no such bag' % bag_path)
    try:
        with rosbag.Bag(bag_path) as bag:
            topics = bag.get_type_and_topic_info().topics
    except (rosbag.ROSBagException, OSError) as error:
        raise ReprocessError('video bag %s: not a readable bag (%s)' % (bag_path, error))
    found = [name for name in names
             if getattr(topics.get(VIDEO_IMAGES.format(camera=name)), 'msg_type', None) == IMAGE]
    if not found:
        raise ReprocessError('video bag %s has no images of %s (%s): not a video bag of this arena?'
                             % (bag_path, ', '.join(names), VIDEO_IMAGES.format(camera='NAME')))
    return found


def recorded_span(bag):
    """(start, end) genpy.Time of an open rosbag.Bag, holding its first and last messages' times:
    rosbag gives them in float seconds, a quarter of a microsecond coarse at today's times, so the
    span is widened by a microsecond (frames are milliseconds apart)."""
    import genpy
    margin = genpy.Duration(0, 1000)
    return genpy.Time.from_sec(bag.get_start_time()) - margin, genpy.Time.from_sec(bag.get_end_time()) + margin


def retracked_frames(video_path, name, tracker_config, problems, span=None):
    """([Frame] of camera `name`'s images in the video bag at `video_path` tracked again — the tracker
    node's detection (tycho_tracker.tracker.MarkerTracker) on every image, in recorded order —, [(time,
    topic, raw message, None)] of the tracker's two outputs for the new bag). Only the images recorded
    within `span` (start, end: genpy.Time; the summary bag's), if given. Images that cannot be read are
    counted in `problems`."""
    import rosbag
    from cv_bridge import CvBridge
    from tycho_common.images import grey_frame, input_problem
    from tycho_tracker.tracker import MarkerTracker
    tracker, bridge = MarkerTracker.from_config(tracker_config), CvBridge()
    stamps = StampCheck(math.inf, math.inf)
    frames, outputs = [], []
    with rosbag.Bag(video_path) as bag:
        start, end = span or (None, None)
        for _, msg, t in bag.read_messages(topics=[VIDEO_IMAGES.format(camera=name)], start_time=start, end_time=end):
            what = 'tracker %s' % name
            problem = input_problem(msg, stamps, t.to_sec(), what)
            grey, problem = (None, problem) if problem else grey_frame(msg, bridge, what)
            if problem:
                _count(problems, *problem)
                continue
            stamp = msg.header.stamp
            positions, corners = tracker.messages(grey, stamp.secs, stamp.nsecs, msg.header.frame_id)
            corners.header.stamp = stamp
            frames.append(Frame(t.to_sec(), stamp.to_nsec(), corners))
            outputs += [(t.to_sec(), '/%s/%s' % (name, topic), raw_message(output), None)
                        for topic, output in ((POSITIONS_TOPIC, positions), (CORNERS_TOPIC, corners))]
    return frames, outputs


def _count(problems, kind, text):
    count, example = problems.get(kind, (0, text))
    problems[kind] = (count + 1, example)


def read_ticks(bag):
    """([tick times], {camera: {stamp ns: the index of the tick that took its frame}}) of the fusion's
    record of its ticks in an open rosbag.Bag (two ticks may have one time: a fusion catching up);
    ([], {}) without one."""
    topics = bag.get_type_and_topic_info().topics
    if TICKS_TOPIC not in topics or topics[TICKS_TOPIC].msg_type != FUSION_TICK:
        return [], {}
    times, taken = [], collections.defaultdict(dict)
    for _, msg, _ in bag.read_messages(topics=[TICKS_TOPIC]):
        times.append(msg.header.stamp.to_sec())
        for camera, stamp in zip(msg.cameras, msg.stamps):
            taken[camera].setdefault(stamp.to_nsec(), len(times) - 1)
    return times, dict(taken)


def tick_times(known, period, start, end, exact=True):
    """The times (s) of the fusion's ticks from `start` to `end`. Exact: `known` is the fusion's record
    of its ticks, kept as it is, and continued every `period` after its last. Else `known` are the
    times its outputs were recorded (each tick's together, just after it), and in between, wherever
    none is known, a tick every `period` on from the one before."""
    if exact and len(known):
        after = known[-1] + period * np.arange(1, max(0, int(math.ceil((end - known[-1]) / period))) + 1)
        return np.concatenate([np.asarray(known, np.float64), after])
    recorded = np.unique(np.asarray(known, np.float64))
    if len(recorded):
        recorded = recorded[np.concatenate([[True], np.diff(recorded) > period / 3.0])]   # one per tick
    ticks, last = [], None
    for tick in list(recorded[(recorded >= start - period) & (recorded <= end)]) + [math.inf]:
        origin, n = (start, 0) if last is None else (last, 1)
        while origin + n * period < min(tick - period / 2.0, end + period / 2.0):
            ticks.append(origin + n * period)
            n += 1
        if tick == math.inf:
            break
        ticks.append(float(tick))
        last = float(tick)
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


Transformed = collections.namedtuple('Transformed', 'name frames arrivals taken stamps counts ids poses covariances '
                                     'calibrations image_size problems tracked')
Transformed.__doc__ = """One camera's frames transformed, those with poses in arrival order: frames
(recorded), arrivals (k,) s, taken (k,) the recorded tick that took each (-1: not recorded), stamps
(k, 2) secs and nsecs, counts (k,) poses each, ids and poses (n,) and (n, 3) x, y, yaw of them all,
covariances (k, 9) the planar covariance of each frame's poses; calibrations [(time, Calibration,
CameraGeometry)];
image_size; problems {kind: (count, an example)}; tracked (re-tracked: the tracker's outputs for the
new bag, retracked_frames)."""


def transform_camera(camera, calibrations, params, tracked=(), problems=None):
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
    problems, rows, which = {} if problems is None else problems, [], 0
    for frame in camera.frames:
        while which + 1 < len(geometries) and geometries[which + 1][0] <= frame.received:
            which += 1
        transformer.geometry = geometries[which][2]
        try:
            decoded, frame_size = frame_of_message(frame.message)
        except MalformedPositions as error:
            _count(problems, error.kind, str(error))
            continue
        problem = stamps.problem(decoded.secs, decoded.nsecs, frame.received, 'transformer ' + camera.name)
        if problem:
            _count(problems, *problem)
            continue
        done = transformer.poses(decoded, frame_size or image_size)
        for problem in done.problems:
            _count(problems, *problem)
        if done.poses:
            rows.append((camera.arrivals.get(frame.stamp_ns, frame.received + delay), decoded.secs, decoded.nsecs,
                         done.poses, camera.taken.get(frame.stamp_ns, -1), done.planar))
    rows.sort(key=lambda row: row[0])
    return Transformed(camera.name, len(camera.frames), np.array([r[0] for r in rows]),
                       np.array([r[4] for r in rows], np.int64),
                       np.array([(r[1], r[2]) for r in rows], np.int64).reshape(-1, 2),
                       np.array([len(r[3]) for r in rows], np.int64),
                       np.array([p.tag_id for r in rows for p in r[3]], np.int64),
                       np.array([(p.x, p.y, p.yaw) for r in rows for p in r[3]], np.float64).reshape(-1, 3),
                       np.array([r[5] for r in rows], np.float64).reshape(-1, 9), geometries, image_size, problems,
                       list(tracked))


def _read_and_transform(bag_path, name, calibration_dir, params, ticks, taken, video=None):
    """Transformed of camera `name` of the bag at `bag_path` (one process per camera); with `video`
    (video bag path, tracker configuration), its frames tracked again from the video bag's images."""
    import rosbag
    problems, frames, tracked = {}, None, []
    with rosbag.Bag(bag_path) as bag:
        if video is not None:     # the experiment is what the summary bag recorded
            frames, tracked = retracked_frames(video[0], name, video[1], problems, recorded_span(bag))
        camera = read_camera(bag, name, ticks, taken, frames)
    chosen = calibrations_of(camera, calibration_dir, params['use_camera_pose'], bag_path)
    return transform_camera(camera, chosen, dict(params, subpixel_corners=camera.subpixel), tracked, problems)


def _time(secs, nsecs=None):
    import genpy
    return genpy.Time.from_sec(max(secs, 0.0)) if nsecs is None else genpy.Time(int(secs), int(nsecs))


def frame_rows(done, order=None):
    """Yields (k, the slice of frame k's poses in done.ids and done.poses) of a Transformed's frames,
    in `order` (indices of the frames; default: arrival order)."""
    ends = np.cumsum(done.counts)
    for k in range(len(done.counts)) if order is None else order:
        yield k, slice(ends[k] - done.counts[k], ends[k])


def frame_poses_of(done, order=None):
    """Yields (arrival, TagPoses, covariance 36) of a Transformed's frames, as its transformer sent them
    (in `order`, indices of the frames; default: arrival order)."""
    for k, rows in frame_rows(done, order):
        planar = tuple(done.covariances[k].tolist())
        poses = [(tag, x, y, yaw) for tag, (x, y, yaw) in zip(done.ids[rows].tolist(), done.poses[rows].tolist())]
        yield (float(done.arrivals[k]), tag_poses_message(_time(*done.stamps[k]), 'odom', poses, planar),
               pose_covariance(planar))


def _frames_of_sensor(done, sensor, ticks):
    """Yields (the index of the tick that fuses it, arrival, sensor, TagPoses) of a Transformed's
    frames, in that order: the recorded tick that took it, or the first at or after its arrival."""
    due = np.where(done.taken >= 0, done.taken, np.searchsorted(ticks, done.arrivals, 'left'))
    order = np.lexsort((done.arrivals, due)).tolist()
    for index, (arrival, message, _) in zip(due[order].tolist(), frame_poses_of(done, order)):
        yield index, arrival, sensor, message


def camera_odometry_bytes(stamp, frame_id, ids, poses, covariance):
    """The serialised /<camera>/epuck_<j>/odom messages of one frame's tags `ids` (n,) at `poses` (n, 3:
    x, y, yaw), stamped (secs, nsecs), as the transformer publishes them
    (tycho_common.odometry.planar_odometry: the pose, its covariance, no twist)."""
    poses = np.asarray(poses, np.float64).reshape(-1, 3)
    body = np.zeros((len(poses), ODOMETRY_DOUBLES))
    body[:, 0], body[:, 1] = poses[:, 0], poses[:, 1]
    body[:, 5], body[:, 6] = np.sin(poses[:, 2] / 2.0), np.cos(poses[:, 2] / 2.0)
    body[:, 7:43] = covariance
    secs, nsecs = int(stamp[0]), int(stamp[1])
    return odometry_bytes_batch([(secs, nsecs, frame_id, 'base_link_%d' % j) for j in ids], body)


def fusion_of(settings, params, names):
    """(FusionConfig, FusionEngine) of robot_localization-style `settings` with one input per camera of
    `names`, and the fusion's own params (tycho_fusion.config.FUSION_PARAMS read)."""
    try:
        config = fusion_config(camera_inputs(settings, names))
    except FusionConfigError as error:
        raise ReprocessError('fusion configuration: %s' % error)
    return config, FusionEngine.from_params(config, params)


def fused_messages(config, engine, params, transformed, ticks, problems):
    """Yields (time, topic, serialised Odometry) of the fused poses at `ticks` (tick_times), as the
    fusion node computes them from the transformed cameras' frames, each at the tick the record says
    took it, or else the first at or after it reached the fusion; what it refuses is counted in `problems` {kind: (count, an
    example)}; and (time, TICKS_TOPIC, serialised FusionTick) of every tick, as the node records it."""
    import genpy
    from tycho_msgs.msg import FusionTick
    names = [frames_topic(sensor.topic) for sensor in config.sensors]
    camera_of = [name.strip('/').split('/')[0] for name in names]
    sensor_of = {camera: k for k, camera in enumerate(camera_of)}
    views = CameraViews(len(names), config.world_frame, params['view_margin'])
    stamps = StampCheck.from_params(params, simulated=True)
    outlines, frames = [], []     # (time, sensor, view outline) and per camera its frames
    for done in transformed:
        sensor = sensor_of[done.name]
        outlines += [(time_, sensor, view_message(_time(time_), 'odom', geometry.camera.view(done.image_size)))
                     for time_, _, geometry in done.calibrations]
        frames.append(_frames_of_sensor(done, sensor, ticks))
    outlines.sort(key=lambda item: item[0])
    incoming = heapq.merge(*frames, key=lambda item: item[:2])
    waiting = next(incoming, None)
    for index, tick in enumerate(ticks):
        while outlines and outlines[0][0] <= tick:
            _, sensor, outline = outlines.pop(0)
            views.update(sensor, outline, 'view of ' + names[sensor])
        due = []
        while waiting is not None and waiting[0] <= index:
            due.append(waiting[2:])
            waiting = next(incoming, None)
        estimates, tick_problems = fuse_tick(engine, due, float(tick), stamps, views, names)
        record = FusionTick(cameras=[camera_of[sensor] for sensor, _ in due], stamps=[msg.header.stamp for _, msg in due])
        record.header.stamp = genpy.Time(*split_stamps([tick])[0])
        yield float(tick), TICKS_TOPIC, raw_message(record)[1]
        for problem in tick_problems:
            _count(problems, *problem)
        if estimates:
            for estimate, data in zip(estimates, fused_odometry_bytes(config, estimates)):
                yield float(tick), '/epuck_%d/odometry/filtered' % estimate.tag_id, data


def _fuse_into(connection, config, engine, params, transformed, ticks):
    """The fusion's process: fused_messages sent on `connection` in batches, then its problems."""
    try:
        problems, batch = {}, []
        for item in fused_messages(config, engine, params, transformed, ticks, problems):
            batch.append(item)
            if len(batch) >= BATCH:
                connection.send(('poses', batch))
                batch = []
        connection.send(('poses', batch))
        connection.send(('end', problems))
    except Exception as error:     # said in the writing process, which then stops
        connection.send(('error', '%s: %s' % (type(error).__name__, error)))
    finally:
        connection.close()


def _received(connection, problems):
    """Yields the (time, topic, data) the fusion's process sends; its problems into `problems`."""
    while True:
        try:
            kind, value = connection.recv()
        except EOFError:
            raise ReprocessError('the fusion\'s process ended without finishing')
        if kind == 'poses':
            for item in value:
                yield item
        elif kind == 'end':
            problems.update(value)
            return
        else:
            raise ReprocessError('the fusion failed: %s' % value)


def made_again(topic):
    return any(pattern.match(topic) for pattern in MADE_AGAIN) or topic.endswith(_MADE_AGAIN_SUFFIXES)


def raw_message(msg):
    """rosbag's raw form of a message."""
    buffer = io.BytesIO()
    msg.serialize(buffer)
    return msg._type, buffer.getvalue(), msg._md5sum, None, type(msg)


def calibration_messages(done):
    """(time, topic, raw message, connection header) of a camera's calibration and view (a Transformed),
    each latched, in time order."""
    from tycho_msgs.msg import CalibrationFile
    items = []
    for time_, calibration, geometry in done.calibrations:
        message = CalibrationFile(path=calibration.path, yaml=yaml.safe_dump(calibration.values, default_flow_style=None))
        message.header.stamp = _time(time_)
        view = view_message(_time(time_), 'odom', geometry.camera.view(done.image_size))
        for topic, msg in (('/%s/calibration' % done.name, message), ('/%s/view' % done.name, view)):
            header = dict(LATCHED, topic=topic, type=msg._type, md5sum=msg._md5sum, message_definition=msg._full_text)
            items.append((max(time_, 0.0), topic, raw_message(msg), header))
    return items


def view_messages(done):
    """calibration_messages' views alone."""
    return [item for item in calibration_messages(done) if item[1].endswith('/view')]


def pose_messages(done, odometry):
    """(time, topic, raw message, None) of a camera's poses (/<name>/epuck_<j>/odom), in arrival order."""
    for k, rows in frame_rows(done):
        ids = done.ids[rows].tolist()
        covariance = pose_covariance(tuple(done.covariances[k].tolist()))
        for j, data in zip(ids, camera_odometry_bytes(done.stamps[k], 'odom', ids, done.poses[rows], covariance)):
            yield (float(done.arrivals[k]), '/%s/epuck_%d/odom' % (done.name, j),
                   (ODOMETRY, data, odometry._md5sum, None, odometry), None)


Summary = collections.namedtuple('Summary', 'output frames fused problems seconds')


class _OfflineFusion(object):
    """The built-in fusion of fused_messages in a process of its own, sending what it makes through a
    pipe: `messages` yields them as the writer merges them (time, topic, raw message, None)."""

    def __init__(self, context, config, engine, fusion_params, transformed, ticks, problems):
        from nav_msgs.msg import Odometry
        from tycho_msgs.msg import FusionTick
        self.receiving, sending = context.Pipe(duplex=False)
        self.process = context.Process(target=_fuse_into, daemon=True,
                                       args=(sending, config, engine, fusion_params, transformed, ticks))
        self.process.start()
        sending.close()
        self.messages = ((t, topic, (ODOMETRY, data, Odometry._md5sum, None, Odometry) if topic != TICKS_TOPIC else
                          (FUSION_TICK, data, FusionTick._md5sum, None, FusionTick), None)
                         for t, topic, data in _received(self.receiving, problems))

    def close(self):
        self.process.join(5.0)
        if self.process.is_alive():
            self.process.terminate()
        self.receiving.close()


class _PlayedFusion(object):
    """The fusion nodes fed by a play of the transformed cameras' poses (tycho_recorder.refusion), done
    before the writing starts: `messages` yields what they published, from the bag it was recorded in."""

    def __init__(self, fusion, settings, names, tags, transformed, rate, say):
        import rosbag
        from tycho_recorder import refusion
        self.workdir = tempfile.mkdtemp(prefix='tycho-refusion-')
        try:
            played = os.path.join(self.workdir, 'input.bag')
            if refusion.write_input_bag(played, refusion.played_inputs(fusion, transformed, tags)) is None:
                raise ReprocessError('no camera has a pose to fuse')
            reads, publishes = refusion.fusion_topics(fusion, names, tags)
            recorded = os.path.join(self.workdir, 'fused.bag')
            refusion.play_into_fusion(played, refusion.fusion_launch_xml(fusion, settings, names, tags), reads,
                                      publishes, recorded, rate, self.workdir, say)
            self.bag = rosbag.Bag(recorded)
        except BaseException:
            shutil.rmtree(self.workdir, ignore_errors=True)
            raise
        self.messages = ((t.to_sec(), topic, raw, header, t) for topic, raw, t, header in
                         self.bag.read_messages(raw=True, return_connection_header=True))

    def close(self):
        self.bag.close()
        shutil.rmtree(self.workdir, ignore_errors=True)


def reprocess(bag_path, names, transformer_params, fusion_settings, fusion_params, calibration_dir='', output='',
              progress=None, video_bag='', tracker_config=None, fusion='builtin', played=False, rate=1.0):
    """Re-processes the summary bag at `bag_path` for the cameras `names` (the arena description's, in
    its order); writes the new bag (output_path) through BAG.active, renamed when complete. With
    `video_bag`, the cameras whose images it holds are tracked again from them (`tracker_config`: the
    tracker's parameters, as tracker_detector.yaml), and their tracker outputs too are new. The
    fusion: `fusion_settings` (robot_localization's keys) and `fusion_params` (the built-in fusion's
    own, tycho_fusion.config.FUSION_PARAMS read; its tags are the ones fused). The built-in fusion
    runs without ROS, in a process of its own while this one writes; robot_localization, or the
    built-in one when `played`, runs as nodes fed by a play at `rate` (tycho_recorder.refusion).
    Summary: its path, frames per camera, fused poses written, problems {camera or 'fusion': {kind:
    (count, example)}}, seconds taken. ReprocessError for what cannot be done."""
    import genpy
    import rosbag
    from nav_msgs.msg import Odometry
    began = time.monotonic()
    say = progress or (lambda text: None)
    if fusion not in FUSIONS:
        raise ReprocessError('fusion %s: must be one of %s' % (fusion, ', '.join(FUSIONS)))
    played = played or fusion != 'builtin'
    if played:
        from tycho_recorder.refusion import require_fusion
        require_fusion(fusion)
    if not os.path.isfile(bag_path):
        raise ReprocessError('%s: no such bag' % bag_path)
    target = output_path(bag_path, output)
    try:
        source = rosbag.Bag(bag_path)
    except (rosbag.ROSBagException, OSError) as error:
        raise ReprocessError('%s: not a readable bag (%s); a .bag.active file must be reindexed first' % (bag_path, error))
    config, engine = (None, None) if played else fusion_of(fusion_settings, fusion_params, names)
    retracked = video_cameras(video_bag, names) if video_bag else []
    context = multiprocessing.get_context('fork')
    with source:
        topics = source.get_type_and_topic_info().topics
        for name in names:
            if name not in retracked:
                tracker_topic(topics, name)
        end = source.get_end_time()
        known, taken = read_ticks(source)
        exact = bool(known)
        if not exact:      # a bag recorded before the fusion recorded its ticks: when its outputs were recorded
            fused_topics = [t for t in topics if FUSED_TOPIC.match(t)]
            known = [t.to_sec() for _, _, t in source.read_messages(topics=fused_topics, raw=True)] if fused_topics else []
        workers = max(1, min(len(names), os.cpu_count() or 1))
        with concurrent.futures.ProcessPoolExecutor(workers, context) as pool:
            jobs = [pool.submit(_read_and_transform, bag_path, name, calibration_dir, transformer_params, known,
                                taken.get(name), (video_bag, tracker_config or {}) if name in retracked else None)
                    for name in names]
            transformed = [job.result() for job in jobs]
        for done in transformed:
            say('%s: %d frames %stransformed with %s' % (done.name, done.frames, 'tracked again from %s and '
                                                         % video_bag if done.tracked else '', done.calibrations[-1][1].path))
        fusion_problems, written = {}, 0
        if played:
            fused = _PlayedFusion(fusion, fusion_settings if fusion != 'builtin' else dict(fusion_settings, **fusion_params),
                                  names, fusion_params['tags'], transformed, rate, say)
        else:
            arrivals = [done.arrivals for done in transformed if len(done.arrivals)]
            ticks = tick_times(known, 1.0 / config.frequency, min(a[0] for a in arrivals),
                               max([end] + [a[-1] for a in arrivals]), exact) if arrivals else []
            fused = _OfflineFusion(context, config, engine, fusion_params, transformed, ticks, fusion_problems)
        partial = target + '.active'
        try:
            calibrations = sorted((item for done in transformed for item in calibration_messages(done)),
                                  key=lambda item: item[0])
            new = heapq.merge(iter(calibrations), fused.messages,
                              *([pose_messages(done, Odometry) for done in transformed]
                                + [iter(sorted(done.tracked, key=lambda item: item[0])) for done in transformed]),
                              key=lambda item: item[0])
            tracked_again = {'/%s/%s' % (name, topic) for name in retracked for topic in (CORNERS_TOPIC, POSITIONS_TOPIC)}
            kept = [t for t in topics if not made_again(t) and t not in tracked_again]
            old = ((t.to_sec(), topic, raw, header, t) for topic, raw, t, header in
                   source.read_messages(topics=kept, raw=True, return_connection_header=True))
            with rosbag.Bag(partial, 'w') as out:
                for item in heapq.merge(old, new, key=lambda item: item[0]):
                    stamp = item[4] if len(item) > 4 else genpy.Time.from_sec(max(item[0], 0.0))
                    out.write(item[1], item[2], stamp, raw=True, connection_header=item[3])
                    written += FUSED_TOPIC.match(item[1]) is not None
            os.replace(partial, target)
        finally:
            fused.close()
            if os.path.exists(partial):
                os.remove(partial)
    problems = {done.name: done.problems for done in transformed if done.problems}
    if fusion_problems:
        problems['fusion'] = fusion_problems
    return Summary(target, {done.name: done.frames for done in transformed}, written, problems,
                   time.monotonic() - began)
