"""Accuracy of tracking output against the simulator's ground truth (tests, benchmarks, the demo report)."""
import bisect
import collections
import math

import numpy as np

from tycho_common.odometry import yaw_of
from tycho_common.positions import EDGE_MARGIN, MIN_EDGE_MARGIN
from tycho_sim.world import TAG_SIZE, arena_to_world, marker_corners_world


def truth_by_stamp(truth_messages):
    """{stamp: {tag id: (x, y, yaw)}} of /sim/epuck_<j>/ground_truth messages ({tag id: [msgs]})."""
    table = {}
    for tag_id, msgs in truth_messages.items():
        for m in msgs:
            table.setdefault(m.header.stamp, {})[tag_id] = (
                m.pose.pose.position.x, m.pose.pose.position.y, yaw_of(m.pose.pose.orientation))
    return table


def tags_in_view(camera, truths, arena_origin):
    """IDs whose whole 5 cm tag lies inside `camera`'s image."""
    inside = set()
    for tag_id, (x, y, yaw) in truths.items():
        corners = marker_corners_world(*arena_to_world(x, y, yaw, arena_origin), size=TAG_SIZE)
        if camera.sees(camera.project(corners)):
            inside.add(tag_id)
    return inside


def tags_usable(camera, truths, arena_origin, edge_margin=EDGE_MARGIN):
    """IDs whose marker a transformer takes from `camera`'s image: its corners inside the image by
    `edge_margin` of its side, as tycho_common.positions.usable_markers asks (a tag can be in view, its
    marker detected, and still too near the edge to be used)."""
    usable = set()
    for tag_id, (x, y, yaw) in truths.items():
        corners = camera.project(marker_corners_world(*arena_to_world(x, y, yaw, arena_origin)))
        side = np.mean(np.hypot(*(np.roll(corners, -1, axis=0) - corners).T))
        if camera.sees(corners, max(MIN_EDGE_MARGIN, edge_margin * side)):
            usable.add(tag_id)
    return usable


def detection_tally(camera, reports, truths, arena_origin, entry_frames=0):
    """(tags in view, of them reported, [(stamp, missed tag id)]) over `reports` [(stamp, reported
    IDs)] of one camera, for the stamps whose ground truth is in `truths` (truth_by_stamp). With
    `entry_frames` a tag counts as in view only once it was in view in that many reports before
    (a tracker's stated bound for finding a tag that enters the view)."""
    expected = found = 0
    missed = []
    history = collections.deque(maxlen=entry_frames)
    for stamp, reported in reports:
        if stamp not in truths:
            continue
        in_view = tags_in_view(camera, truths[stamp], arena_origin)
        settled = set(in_view).intersection(*history) if len(history) == entry_frames else set()
        history.append(in_view)
        in_view = settled
        expected += len(in_view)
        found += len(in_view & set(reported))
        missed += [(stamp, tag_id) for tag_id in sorted(in_view - set(reported))]
    return expected, found, missed


def camera_errors(odom_messages, truths):
    """(position errors m, yaw errors rad, unmatched count) of {tag id: [odom msgs]} vs truth;
    messages stamped outside the recorded truth's time span are left out."""
    positions, yaws, unmatched = [], [], 0
    first, last = min(truths), max(truths)
    for tag_id, msgs in odom_messages.items():
        for m in msgs:
            if not first <= m.header.stamp <= last:
                continue
            truth = truths.get(m.header.stamp, {}).get(tag_id)
            if truth is None:
                unmatched += 1
                continue
            positions.append(math.hypot(m.pose.pose.position.x - truth[0], m.pose.pose.position.y - truth[1]))
            yaws.append(abs(math.remainder(yaw_of(m.pose.pose.orientation) - truth[2], 2 * math.pi)))
    return np.array(positions), np.array(yaws), unmatched


def tag_pose_offsets(frames, truths, since=-math.inf, until=math.inf):
    """(truths (n, 2), poses less truths (n, 2)) in metres of the tags in TagPoses `frames` stamped in
    [since, until) whose stamp and tag are in `truths` (truth_by_stamp)."""
    where, off = [], []
    for frame in frames:
        truth = truths.get(frame.header.stamp)
        if truth is None or not since <= frame.header.stamp.to_sec() < until:
            continue
        for p in frame.tags:
            if p.id in truth:
                where.append(truth[p.id][:2])
                off.append((p.x - truth[p.id][0], p.y - truth[p.id][1]))
    return np.array(where, float).reshape(-1, 2), np.array(off, float).reshape(-1, 2)


def bag_odometry(path):
    """({camera: {tag: [Odometry]}}, {tag: [fused Odometry]}) of a summary bag: every camera's poses
    (/<camera>/epuck_<j>/odom) and the fused ones (/epuck_<j>/odometry/filtered)."""
    import rosbag
    from tycho_common.bags import CAMERA_POSE_TOPIC, FUSED_TOPIC
    cameras, fused = {}, {}
    with rosbag.Bag(path) as bag:
        topics = [t for t in bag.get_type_and_topic_info().topics if CAMERA_POSE_TOPIC.match(t) or FUSED_TOPIC.match(t)]
        for topic, msg, _ in bag.read_messages(topics=topics):
            own, together = CAMERA_POSE_TOPIC.match(topic), FUSED_TOPIC.match(topic)
            if own:
                cameras.setdefault(own.group(1), {}).setdefault(int(own.group(2)), []).append(msg)
            else:
                fused.setdefault(int(together.group(1)), []).append(msg)
    return cameras, fused


STALE_SIGMA = 5e-3     # m: a fused pose whose stated standard deviation is larger is stale (no camera sees it)


def bag_accuracy(path, truth, cameras, since=0.0, max_sigma=STALE_SIGMA):
    """({camera: p95 of its poses' position error, m}, fused position RMSE m) of the summary bag at
    `path` against the simulator's ground truth {tag: [Odometry]}, for the camera names `cameras`;
    only the poses stamped from `since` (s) on, and of the fused ones only those the fusion states
    within `max_sigma` (a stale robot is held where a camera last saw it: its error is how far it
    has moved since, which its covariance says)."""
    own, fused = bag_odometry(path)
    own = {name: {tag: [m for m in msgs if m.header.stamp.to_sec() >= since] for tag, msgs in tags.items()}
           for name, tags in own.items()}
    fused = {tag: [m for m in msgs if m.header.stamp.to_sec() >= since and m.pose.covariance[0] <= max_sigma ** 2]
             for tag, msgs in fused.items()}
    table = truth_by_stamp(truth)
    per_camera = {name: p95(camera_errors(own.get(name, {}), table)[0]) for name in cameras}
    errors = [e for tag, msgs in fused.items() if tag in truth for _, e, _ in fused_errors(msgs, TruthTrack(truth[tag]))]
    return per_camera, rmse(errors)


def p95(values):
    return float(np.percentile(values, 95)) if len(values) else float('nan')


class TruthTrack(object):
    """One tag's ground truth, interpolated in time (yaw unwrapped)."""

    def __init__(self, messages):
        messages = sorted(messages, key=lambda m: m.header.stamp)
        self.t = np.array([m.header.stamp.to_sec() for m in messages])
        self.x = np.array([m.pose.pose.position.x for m in messages])
        self.y = np.array([m.pose.pose.position.y for m in messages])
        self.yaw = np.unwrap([yaw_of(m.pose.pose.orientation) for m in messages])
        self.speed = np.array([math.hypot(m.twist.twist.linear.x, m.twist.twist.linear.y) for m in messages])

    def covers(self, t):
        return len(self.t) > 1 and self.t[0] <= t <= self.t[-1]

    def at(self, t):
        return (float(np.interp(t, self.t, self.x)), float(np.interp(t, self.t, self.y)),
                float(np.interp(t, self.t, self.yaw)))


MOVING = 0.01          # m/s: a robot faster than this is moving
TRANSITION = 0.5       # s after a robot's speed crossed MOVING: it is stopping or starting
DEAD_STEP = 0.05       # m/s: a change of speed at least this large between two truth samples is dead


def speed_steps(track):
    """[(t, 'stop' | 'start')]: the truth samples before a robot stopped dead (from ≥ DEAD_STEP to below
    MOVING) or started dead (the other way round) by the next sample."""
    out = []
    for k in range(len(track.t) - 1):
        before, after = track.speed[k], track.speed[k + 1]
        if before >= DEAD_STEP and after < MOVING:
            out.append((float(track.t[k]), 'stop'))
        elif before < MOVING and after >= DEAD_STEP:
            out.append((float(track.t[k]), 'start'))
    return out


def motion_phases(track, stamps):
    """'moving', 'stopped' or 'stopping/starting' (within TRANSITION s after the robot's speed crossed
    MOVING) at each of `stamps`, from the truth."""
    moving = track.speed > MOVING
    changes = track.t[:-1][moving[1:] != moving[:-1]]
    out = []
    for s in stamps:
        k = int(np.clip(np.searchsorted(track.t, s), 0, len(track.t) - 1))
        before = changes[changes <= s]
        if len(before) and s - before[-1] <= TRANSITION:
            out.append('stopping/starting')
        else:
            out.append('moving' if moving[k] else 'stopped')
    return out


def fused_errors(fused_messages, track):
    """[(stamp, position error m, yaw error rad)] of fused odometry against a TruthTrack."""
    out = []
    for m in fused_messages:
        t = m.header.stamp.to_sec()
        if not track.covers(t):
            continue
        x, y, yaw = track.at(t)
        out.append((t, math.hypot(m.pose.pose.position.x - x, m.pose.pose.position.y - y),
                    abs(math.remainder(yaw_of(m.pose.pose.orientation) - yaw, 2 * math.pi))))
    return out


def rmse(values):
    return float(np.sqrt(np.mean(np.square(values)))) if len(values) else float('nan')


MisreadTally = collections.namedtuple('MisreadTally', 'poses ghosts far')
MisreadTally.__doc__ = """Of one camera's published poses: how many, how many of IDs no robot carries, how
many of real IDs farther than `far` from their robot."""


def misread_tally(truth, poses, robot_ids, far=0.05):
    """MisreadTally of one camera's poses {tag id: [(t, x, y)]} against truth {stamp (s, rounded to the
    µs): {tag id: (x, y)}} of robots `robot_ids`; poses without truth at their stamp are not judged far."""
    count = ghosts = too_far = 0
    for tag_id, messages in poses.items():
        for t, x, y in messages:
            count += 1
            if tag_id not in robot_ids:
                ghosts += 1
                continue
            where = truth.get(round(t, 6), {}).get(tag_id)
            too_far += where is not None and math.hypot(x - where[0], y - where[1]) > far
    return MisreadTally(count, ghosts, too_far)


def first_detection_delays(detections, published, lost_after=1.0, known=3):
    """Frames between a tag's first detection by a camera (after lost_after s without one) and that
    camera's first published pose of it: detections [(t, [ids])] of the camera's tracker frames,
    published {tag id: [(t, …)]}. A tag entering the view is detected again in one of the next two
    frames; a detection that is not (a one-frame misread) is no appearance, nor is a tag already in
    view in the first `known` frames of the recording. Appearances never published are left out."""
    frames = sorted(detections)
    times = [t for t, _ in frames]
    id_sets = [set(ids) for _, ids in frames]
    out_times = {tag_id: sorted(m[0] for m in messages) for tag_id, messages in published.items()}
    last_seen = {tag_id: t for t, ids in frames[:known] for tag_id in ids}
    delays = []
    for index, (t, ids) in enumerate(frames[known:], known):
        for tag_id in ids:
            again = any(tag_id in later for later in id_sets[index + 1:index + 3])
            if t - last_seen.get(tag_id, -float('inf')) > lost_after and again:
                after = [s for s in out_times.get(tag_id, []) if s >= t - 1e-6]
                if after:
                    delays.append(bisect.bisect_left(times, after[0] - 1e-6) - index)
            last_seen[tag_id] = t
    return delays


def position_errors(truth, poses, tag_id):
    """Distances (m) of poses [(t, x, y)] of `tag_id` from its truth {stamp: {tag id: (x, y)}},
    interpolated in time (fused poses are also stamped between images); poses outside the truth's
    time span are left out."""
    track = sorted((t, xy) for t, tags in truth.items() for i, xy in tags.items() if i == tag_id)
    if len(track) < 2:
        return []
    t = np.array([s for s, _ in track])
    x, y = np.array([xy[0] for _, xy in track]), np.array([xy[1] for _, xy in track])
    return [math.hypot(px - np.interp(s, t, x), py - np.interp(s, t, y)) for s, px, py in poses if t[0] <= s <= t[-1]]
