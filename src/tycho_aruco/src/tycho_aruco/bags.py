"""The analysis bags: which files of a directory are bags, and what one holds per camera.

A bag holds, per camera (namespace) C, `/C/tracker/positions_stamped` (the frames), `/C/epuck_<j>/odom`
(its detections) and, when recorded, `/C/view` (its calibrated view outline). Topic names are parsed
whole (any camera name, any tag ID), not by character offset as the original did; a namespace is a
camera when its frames are in the bag."""
import collections
import os
import re

import numpy as np

from tycho_aruco.rates import CameraRecord
from tycho_common.bags import RECORDER_STATE, bags_in, recorder_span

FRAMES_TOPIC = re.compile(r'^/([^/]+)/tracker/positions_stamped$')
DETECTION_TOPIC = re.compile(r'^/([^/]+)/epuck_([0-9]+)/odom$')
VIEW_TOPIC = re.compile(r'^/([^/]+)/view$')

BagContents = collections.namedtuple('BagContents', 'name duration cameras settled confirmed recorder_problem')
BagContents.__doc__ = """name (file name), duration (s), cameras ({camera: CameraRecord} of every camera in the
bag, counted from when every topic was recorded), settled ({camera: s of its frames left out at the
start}), confirmed (whether that moment is the Tycho recorder's confirmed start, recorded in the bag on
its state topic, rather than estimated), recorder_problem (the recorder's reason when its bag holds its
state but no confirmed start: it failed to start, or None)."""
SUBSCRIPTION_GAP = 0.5e9   # ns: rosbag subscribes in one burst; a first pose after a longer gap is a tag
#                            the transformer held back (e.g. at the image's edge), not a late subscription


def settle_time(first_frame_ids, first_frame, detections):
    """The stamp (ns) from which the tags the tracker saw in the camera's first frame have their poses
    in the bag. `rosbag record` subscribes to the ~150 topics one after another: for the first second
    or so some tags' epuck_<j>/odom are not recorded yet, although the camera published them (they
    would count as missed). The first poses of those tags come in one burst, as rosbag subscribes: the
    end of that burst. detections: {tag: (stamps, xy)}."""
    start = first_frame
    for first in sorted(int(detections[tag][0][0]) for tag in first_frame_ids if tag in detections):
        if first - start > SUBSCRIPTION_GAP:
            break
        start = max(start, first)
    return start


def camera_order(name):
    """Sort key of camera names: cam_2 before cam_10."""
    return [int(part) if part.isdigit() else part for part in re.split(r'([0-9]+)', name)]


class BagDirectoryError(ValueError):
    """A directory that cannot be analysed; the text says why and what to do."""


def bag_files(directory):
    """(bag paths sorted by name, [(path, why skipped)]) of `directory` (tycho_common.bags.bags_in);
    the analysis' own PDF, PNG and CSV outputs are ignored with every other file."""
    if not os.path.isdir(directory):
        raise BagDirectoryError('%s is not a directory: give the directory of the analysis bags (default '
                                '../rosbags, relative to where you run it)' % directory)
    return bags_in(directory)


def read_bag(path):
    """BagContents of the bag at `path` (rosbag's errors propagate: the caller reports and skips)."""
    import rosbag
    with rosbag.Bag(path) as bag:
        info = bag.get_type_and_topic_info().topics
        duration = bag.get_end_time() - bag.get_start_time() if info else 0.0
        frames, detections, views, first_ids, states = {}, {}, {}, {}, []
        wanted = [topic for topic, entry in info.items() if entry.msg_type == RECORDER_STATE]
        for topic in info:
            match = FRAMES_TOPIC.match(topic)
            if match:
                frames[match.group(1)] = []
        for topic in info:
            match = FRAMES_TOPIC.match(topic) or DETECTION_TOPIC.match(topic) or VIEW_TOPIC.match(topic)
            if match and match.group(1) in frames:
                wanted.append(topic)
        for topic, msg, _ in bag.read_messages(topics=wanted):
            if info[topic].msg_type == RECORDER_STATE:
                states.append((msg.header.stamp.to_nsec(), msg.state, msg.reason))
                continue
            match = FRAMES_TOPIC.match(topic)
            if match:
                if len(msg.data) >= 2:
                    stamp = int(msg.data[0]) * 1000000000 + int(msg.data[1])
                    frames[match.group(1)].append(stamp)
                    if stamp < first_ids.get(match.group(1), (float('inf'),))[0]:
                        first_ids[match.group(1)] = (stamp, set(int(i) for i in msg.data[2::9]))
                continue
            match = DETECTION_TOPIC.match(topic)
            if match:
                position = msg.pose.pose.position
                detections.setdefault((match.group(1), int(match.group(2))), []).append(
                    (msg.header.stamp.to_nsec(), position.x, position.y))
                continue
            match = VIEW_TOPIC.match(topic)
            if match and len(msg.polygon.points) >= 3:
                views[match.group(1)] = np.array([(p.x, p.y) for p in msg.polygon.points])
    cameras, settled = {}, {}
    span = recorder_span([(t, state) for t, state, _ in sorted(states)])
    for camera in sorted(frames, key=camera_order):
        own = {}
        for (name, tag), rows in detections.items():
            if name == camera:
                rows.sort()
                own[tag] = (np.array([r[0] for r in rows], np.int64),     # ns stamps stay integers
                            np.array([r[1:] for r in rows], np.float64).reshape(-1, 2))
        stamps = np.unique(np.array(frames[camera], np.int64))
        if len(stamps):
            first, ids = first_ids[camera]
            start, end = span if span else (settle_time(ids, first, own), 2 ** 62)
            settled[camera] = max(0, start - first) * 1e-9
            stamps = stamps[(stamps >= start) & (stamps < end)]
            own = {tag: (s[(s >= start) & (s < end)], xy[(s >= start) & (s < end)]) for tag, (s, xy) in own.items()}
            own = {tag: value for tag, value in own.items() if len(value[0])}
        cameras[camera] = CameraRecord(stamps, own, views.get(camera))
    problem = None
    if states and span is None:
        problem = next((reason for _, state, reason in sorted(states) if state in ('stopping', 'error')), 'no start')
    return BagContents(os.path.basename(path), duration, cameras, settled, span is not None, problem)
