"""Fused trajectories out of summary bags, for a lab's analysis (`rosrun tycho_recorder export`).

Per bag STEM.bag, beside it or in --output:
- STEM-poses.csv (or .parquet): one row per fused output (`/epuck_<j>/odometry/filtered`), in stamp
  order: POSE_COLUMNS;
- STEM-robots.csv: one row per robot: ROBOT_COLUMNS;
- STEM-trajectories.png and .pdf: every robot's path (the outputs no camera backs left out);
- with --camera-poses, STEM-camera-poses.csv: every camera's own poses (`/<camera>/epuck_<j>/odom`);
- STEM-calibration/: the calibration each camera's transformer used (`/<camera>/calibration`), as
  calibration files.

Which cameras saw a robot at an output: those with a pose of its tag stamped at most `seen_within`
before the output. Stale: no camera had a pose of the tag within `stale_after` before it (the fusion
then holds the robot where it was last seen); unknown (empty) in a bag without camera poses.

Tables go through pandas (Debian and Ubuntu ship it as python3-pandas; its CSV writer keeps every
float's shortest exact form, so a value reads back bit for bit) and Parquet through pyarrow (PyPI only:
the workspace's bootstrap installs it; elsewhere --format csv needs nothing more).
"""
import argparse
import collections
import concurrent.futures
import math
import multiprocessing
import os
import sys
import time

import numpy as np

from tycho_common.arena import transformer_calibration_name
from tycho_common.bags import (CALIBRATION_TOPIC, CAMERA_POSE_TOPIC, FUSED_TOPIC, NOT_CLOSED, RECORDER_STATE, bags_in,
                               recorder_span)
from tycho_common.files import atomic_output, write_atomically
from tycho_common.odometry import yaw_of

CALIBRATION = 'tycho_msgs/CalibrationFile'
ODOMETRY = 'nav_msgs/Odometry'
FORMATS = ('csv', 'parquet')
SPLIT_ABOVE = 50000      # messages: a smaller bag is read faster than a second process starts
#: stamp_ns: the header's stamp (ns, exact); time: s since the experiment's start (the recorder's
#: confirmed start when the bag holds its state, else the first fused output); var_*: the covariance's
#: diagonal (m², rad²); cameras: names, space-separated.
POSE_COLUMNS = ['stamp_ns', 'time', 'robot', 'x', 'y', 'yaw', 'var_x', 'var_y', 'var_yaw', 'stale', 'cameras']
CAMERA_POSE_COLUMNS = ['camera', 'robot', 'stamp_ns', 'time', 'x', 'y', 'yaw', 'var_x', 'var_y', 'var_yaw']
#: first, last: s since the start; tracked: s covered by outputs cameras backed, no two more than
#: max_gap apart; gaps: how many longer intervals, the longest of them; distance: m along the path of
#: the backed outputs averaged over distance_step, straight across gaps (a robot standing still for
#: ten minutes with 0.3 mm of jitter an output gains 0.16 m so, 9.5 m without the averaging).
ROBOT_COLUMNS = ['robot', 'first', 'last', 'outputs', 'stale_outputs', 'tracked', 'gaps', 'longest_gap', 'distance']

Settings = collections.namedtuple('Settings', 'seen_within stale_after max_gap distance_step')
DEFAULTS = Settings(seen_within=0.1, stale_after=1.0, max_gap=0.5, distance_step=0.5)

BagPoses = collections.namedtuple('BagPoses', 'fused cameras start_ns calibrations')
BagPoses.__doc__ = """fused ({robot: Poses}), cameras ({(camera, robot): Poses}), start_ns (the
experiment's start), calibrations ({camera: [(stamp ns, path, yaml)]}: what its transformer used)."""
Poses = collections.namedtuple('Poses', 'stamps values')
Poses.__doc__ = """stamps (int64 ns, sorted), values (N × 6: x, y, yaw, var_x, var_y, var_yaw)."""


class ExportError(ValueError):
    """A bag that cannot be exported; the text says why and what to do."""


def odometry_values(msg):
    """(stamp ns, (x, y, yaw, var_x, var_y, var_yaw)) of a nav_msgs/Odometry."""
    pose, covariance = msg.pose.pose, msg.pose.covariance
    return msg.header.stamp.to_nsec(), (pose.position.x, pose.position.y, yaw_of(pose.orientation),
                                        covariance[0], covariance[7], covariance[35])


def _poses(rows):
    rows.sort(key=lambda row: row[0])
    return Poses(np.array([r[0] for r in rows], np.int64), np.array([r[1] for r in rows], np.float64).reshape(-1, 6))


def _read_odometry(path, topics, progress=None):
    """{topic: Poses} of the nav_msgs/Odometry `topics` of the bag at `path`; `progress(done)` as it goes."""
    import rosbag
    rows = {topic: [] for topic in topics}
    with rosbag.Bag(path) as bag:
        for done, (topic, msg, _) in enumerate(bag.read_messages(topics=topics)):
            rows[topic].append(odometry_values(msg))
            if progress is not None and done % 4096 == 0:
                progress(done)
    return {topic: _poses(value) for topic, value in rows.items() if value}


def _halves(counts):
    """`counts` {topic: messages} in two lists of about equal messages."""
    halves, sizes = ([], []), [0, 0]
    for topic in sorted(counts, key=counts.get, reverse=True):
        smaller = int(sizes[1] < sizes[0])
        halves[smaller].append(topic)
        sizes[smaller] += counts[topic]
    return halves


def read_poses(path, progress=None, split_above=SPLIT_ABOVE):
    """BagPoses of the summary bag at `path`; `progress(done, total)` is called as messages are read.
    ExportError for a bag without fused poses. rosbag reads about 55 000 messages a second on a core
    here: a large bag's topics are read in two halves, one by a second process, on a machine with two
    cores or more."""
    import rosbag
    with rosbag.Bag(path) as bag:
        info = bag.get_type_and_topic_info().topics
        fused, cameras = {}, {}
        for topic, entry in info.items():
            match = FUSED_TOPIC.match(topic)
            if match and entry.msg_type == ODOMETRY:
                fused[topic] = int(match.group(1))
            match = CAMERA_POSE_TOPIC.match(topic)
            if match and entry.msg_type == ODOMETRY:
                cameras[topic] = (match.group(1), int(match.group(2)))
        if not fused:
            raise ExportError('no fused poses in it (no nav_msgs/Odometry on /epuck_<j>/odometry/filtered): not a '
                              'summary bag of an experiment? (a video bag holds images only)')
        states = [topic for topic, entry in info.items() if entry.msg_type == RECORDER_STATE]
        state_rows = sorted((msg.header.stamp.to_nsec(), msg.state)
                            for _, msg, _ in (bag.read_messages(topics=states) if states else ()))
        calibration_topics = [topic for topic, entry in info.items()
                              if entry.msg_type == CALIBRATION and CALIBRATION_TOPIC.match(topic)]
        calibrations = collections.defaultdict(list)
        for topic, msg, _ in (bag.read_messages(topics=calibration_topics) if calibration_topics else ()):
            calibrations[CALIBRATION_TOPIC.match(topic).group(1)].append((msg.header.stamp.to_nsec(), msg.path,
                                                                          msg.yaml))
    counts = {topic: info[topic].message_count for topic in list(fused) + list(cameras)}
    total = sum(counts.values())
    here, there = _halves(counts) if total > split_above and (os.cpu_count() or 1) > 1 else (list(counts), [])
    here_total = max(sum(counts[t] for t in here), 1)
    report = None if progress is None else (lambda done: progress(min(int(done * total / here_total), total - 1), total))
    if there:
        with concurrent.futures.ProcessPoolExecutor(1, multiprocessing.get_context('fork')) as pool:
            other = pool.submit(_read_odometry, path, there)
            poses = _read_odometry(path, here, report)
            poses.update(other.result())
    else:
        poses = _read_odometry(path, here, report)
    if progress is not None:
        progress(total, total)
    robots = {fused[topic]: value for topic, value in poses.items() if topic in fused}
    span = recorder_span(state_rows)
    start = span[0] if span else min(int(p.stamps[0]) for p in robots.values())
    return BagPoses(robots, {cameras[topic]: value for topic, value in poses.items() if topic in cameras}, start,
                    {camera: sorted(set(found)) for camera, found in calibrations.items()})


def backing(stamps, camera_poses, settings):
    """(cameras [names that saw the robot at each stamp], stale [bool]) of one robot's outputs at
    `stamps` from its cameras' Poses {camera: Poses}; stale is None without any camera pose."""
    names = [[] for _ in stamps]
    last_seen = np.full(len(stamps), np.iinfo(np.int64).min, np.int64)
    for camera in sorted(camera_poses):
        seen = camera_poses[camera].stamps
        index = np.searchsorted(seen, stamps, side='right') - 1
        before = np.where(index >= 0, seen[np.maximum(index, 0)], np.iinfo(np.int64).min)
        last_seen = np.maximum(last_seen, before)
        for k in np.flatnonzero((index >= 0) & (stamps - before <= round(settings.seen_within * 1e9))):
            names[k].append(camera)
    if not camera_poses:
        return [''] * len(stamps), None
    never = last_seen == np.iinfo(np.int64).min
    stale = never | (stamps - np.where(never, 0, last_seen) > round(settings.stale_after * 1e9))
    return [' '.join(n) for n in names], stale


def pose_table(poses, settings=DEFAULTS):
    """The fused outputs as a pandas DataFrame of POSE_COLUMNS, sorted by stamp then robot."""
    import pandas
    parts = []
    for robot in sorted(poses.fused):
        fused = poses.fused[robot]
        own = {camera: p for (camera, tag), p in poses.cameras.items() if tag == robot}
        names, stale = backing(fused.stamps, own, settings)
        part = pandas.DataFrame(fused.values, columns=['x', 'y', 'yaw', 'var_x', 'var_y', 'var_yaw'])
        part.insert(0, 'stamp_ns', fused.stamps)
        part.insert(1, 'time', (fused.stamps - poses.start_ns) * 1e-9)
        part.insert(2, 'robot', np.full(len(fused.stamps), robot, np.int64))
        part['stale'] = pandas.array(stale if stale is not None else [None] * len(names), dtype='boolean')
        part['cameras'] = names
        parts.append(part)
    table = pandas.concat(parts, ignore_index=True)
    return table.sort_values(['stamp_ns', 'robot'], kind='stable', ignore_index=True)[POSE_COLUMNS]


def camera_pose_table(poses):
    """Every camera's own poses as a DataFrame of CAMERA_POSE_COLUMNS, by camera, robot and stamp."""
    import pandas
    parts = []
    for camera, robot in sorted(poses.cameras):
        own = poses.cameras[(camera, robot)]
        part = pandas.DataFrame(own.values, columns=['x', 'y', 'yaw', 'var_x', 'var_y', 'var_yaw'])
        part.insert(0, 'camera', camera)
        part.insert(1, 'robot', np.full(len(own.stamps), robot, np.int64))
        part.insert(2, 'stamp_ns', own.stamps)
        part.insert(3, 'time', (own.stamps - poses.start_ns) * 1e-9)
        parts.append(part)
    if not parts:
        return pandas.DataFrame(columns=CAMERA_POSE_COLUMNS)
    return pandas.concat(parts, ignore_index=True)[CAMERA_POSE_COLUMNS]


def backed(table):
    """The rows of a pose table that a camera backs (not stale; every row where that is unknown)."""
    return table[~table['stale'].fillna(False).astype(bool)]


def path_length(times, xy, step):
    """m along positions `xy` at `times` (s, sorted), each `step` s averaged first."""
    if len(times) < 2:
        return 0.0
    bins = np.floor((times - times[0]) / step).astype(np.int64)
    _, first, counts = np.unique(bins, return_index=True, return_counts=True)
    means = np.add.reduceat(xy, first, axis=0) / counts[:, None]
    return float(np.sum(np.hypot(*np.diff(means, axis=0).T)))


def robot_summary(table, settings=DEFAULTS):
    """Per robot of a pose table, a DataFrame of ROBOT_COLUMNS."""
    import pandas
    rows = []
    for robot, outputs in table.groupby('robot', sort=True):
        kept = backed(outputs)
        times = kept['time'].to_numpy()
        intervals = np.diff(times)
        long = intervals[intervals > settings.max_gap]
        rows.append((int(robot), float(outputs['time'].iloc[0]), float(outputs['time'].iloc[-1]), len(outputs),
                     len(outputs) - len(kept), float(np.sum(intervals[intervals <= settings.max_gap])), len(long),
                     float(np.max(long)) if len(long) else 0.0,
                     path_length(times, kept[['x', 'y']].to_numpy(), settings.distance_step)))
    return pandas.DataFrame(rows, columns=ROBOT_COLUMNS)


def plot_trajectories(table, title, png, pdf, max_gap=DEFAULTS.max_gap):
    """Every robot's path (backed outputs; a break where they are more than `max_gap` apart), its start
    marked and its ID at its end, written to `png` and `pdf`."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    figure, axes = plt.subplots(figsize=(9, 9))
    colours = plt.get_cmap('tab20')
    for k, (robot, outputs) in enumerate(backed(table).groupby('robot', sort=True)):
        times, x, y = outputs['time'].to_numpy(), outputs['x'].to_numpy(), outputs['y'].to_numpy()
        breaks = np.flatnonzero(np.diff(times) > max_gap) + 1
        colour = colours((2 * k + k // 10) % 20)     # the ten strong colours first, then their light ones
        axes.plot(np.insert(x, breaks, np.nan), np.insert(y, breaks, np.nan), color=colour, linewidth=0.8)
        axes.plot(x[:1], y[:1], 'o', color=colour, markersize=4)
        axes.annotate(str(robot), (x[-1], y[-1]), color=colour, fontsize=8, xytext=(3, 3), textcoords='offset points')
    axes.set_aspect('equal', adjustable='datalim')
    axes.set_xlabel('x (m)')
    axes.set_ylabel('y (m)')
    axes.set_title('%s: fused trajectories (o: start)' % title)
    axes.grid(True, linewidth=0.3)
    with atomic_output(png) as temporary:
        figure.savefig(temporary, format='png', dpi=150)
    with atomic_output(pdf) as temporary:
        figure.savefig(temporary, format='pdf', metadata={'CreationDate': None})
    plt.close(figure)


def write_calibrations(poses, directory, bag_name):
    """Each camera's calibration in the bag as DIRECTORY/<camera>_transformer.yaml (the one in force at
    the start; one that replaced it during the run as <camera>_transformer.<s since the start>s.yaml), a
    calibration_dir for the transformers; returns the paths."""
    written = []
    for camera in sorted(poses.calibrations):
        for k, (stamp, path, text) in enumerate(poses.calibrations[camera]):
            since = (stamp - poses.start_ns) * 1e-9
            name = transformer_calibration_name(camera, None if k == 0 else since)
            written.append(os.path.join(directory, name))
            write_atomically(written[-1], '# %s of %s, %.3f s from the start: %s as its transformer read it\n%s'
                             % ('/%s/calibration' % camera, bag_name, since, path, text))
    return written


def write_table(table, path, fmt):
    with atomic_output(path) as temporary:
        if fmt == 'parquet':
            table.to_parquet(temporary, index=False)
        else:
            table.to_csv(temporary, index=False)


def export_bag(path, output_dir, fmt='csv', camera_poses=False, settings=DEFAULTS, progress=None):
    """Writes the tables and the plot of the bag at `path` into `output_dir`; returns their paths."""
    poses = read_poses(path, progress)
    stem = os.path.join(output_dir, os.path.basename(path)[:-len('.bag')])
    table = pose_table(poses, settings)
    written = [stem + '-poses.' + fmt, stem + '-robots.' + fmt, stem + '-trajectories.png', stem + '-trajectories.pdf']
    write_table(table, written[0], fmt)
    write_table(robot_summary(table, settings), written[1], fmt)
    plot_trajectories(table, os.path.basename(path), written[2], written[3], settings.max_gap)
    if camera_poses:
        written.append(stem + '-camera-poses.' + fmt)
        write_table(camera_pose_table(poses), written[-1], fmt)
    return written + write_calibrations(poses, stem + '-calibration', os.path.basename(path))


DESCRIPTION = """Fused trajectories of recorded experiments, as tables that pandas, R or MATLAB read and a
plot. For each summary bag STEM.bag (a directory: each .bag in it; .bag.active files are named and
skipped) writes STEM-poses.csv (one row per fused output: %s), STEM-robots.csv (one row per robot:
%s) and STEM-trajectories.png/.pdf; with --camera-poses also STEM-camera-poses.csv (every camera's own
poses); the calibrations the bag recorded go into STEM-calibration/ as calibration files. Exit
status: 0 when every bag was exported, 1 when one was not (said why on stderr), 2 for wrong
arguments.""" % (', '.join(POSE_COLUMNS), ', '.join(ROBOT_COLUMNS))


def parse_arguments(argv):
    parser = argparse.ArgumentParser(prog='export', description=DESCRIPTION)
    parser.add_argument('bags', nargs='+', metavar='BAG', help='summary bags, or directories of them')
    parser.add_argument('--format', choices=FORMATS, default='csv', help='of the tables (default csv)')
    parser.add_argument('--output', metavar='DIR', help='where the files go (default: beside each bag)')
    parser.add_argument('--camera-poses', action='store_true', help='also every camera\'s own poses')
    for name, help_text in (('seen-within', 'a camera pose at most S s before an output saw the robot'),
                            ('stale-after', 'no camera pose for S s: the output is stale'),
                            ('max-gap', 'outputs further apart break the track (robots table, plot)'),
                            ('distance-step', 'positions averaged over S s for the distance travelled')):
        default = getattr(DEFAULTS, name.replace('-', '_'))
        parser.add_argument('--' + name, type=float, default=default, metavar='S',
                            help='%s (default %g)' % (help_text, default))
    parser.add_argument('--quiet', action='store_true', help='no progress lines')
    args = parser.parse_args(argv)
    settings = Settings(args.seen_within, args.stale_after, args.max_gap, args.distance_step)
    if not all(math.isfinite(v) and v > 0 for v in settings):
        parser.error('--seen-within, --stale-after, --max-gap and --distance-step must be positive')
    try:
        import pandas
    except ImportError:
        pandas = None
    if pandas is None or tuple(int(part) for part in pandas.__version__.split('.')[:2]) < (1, 1):
        parser.error('the tables need pandas 1.1 or newer (%s): `pip install "pandas>=1.1"`; the workspace\'s '
                     '`make bootstrap` installs it' % ('not installed' if pandas is None else pandas.__version__))
    if args.format == 'parquet':
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            parser.error('--format parquet needs pyarrow (`pip install pyarrow`; the workspace\'s `make bootstrap` '
                         'installs it), or use --format csv')
    return args, settings


class Progress(object):
    """At most one line a second on `stream`: how far into a bag's messages the export is."""
    def __init__(self, name, stream, clock=time.monotonic):
        self.name, self.stream, self.clock, self.last = name, stream, clock, None

    def __call__(self, done, total):
        now = self.clock()
        if done < total and self.last is not None and now - self.last < 1.0:
            return
        if done < total or self.last is not None:
            print('%s: %3.0f %% of %d messages' % (self.name, 100.0 * done / max(total, 1), total), file=self.stream)
        self.last = now


def main(argv=None, out=sys.stdout, err=sys.stderr):
    """The command; its exit status."""
    args, settings = parse_arguments(argv)
    explicit, found, failed = [], [], 0
    for given in args.bags:
        if os.path.isdir(given):
            bags, skipped = bags_in(given)
            for path, why in skipped:
                print('%s: skipped: %s' % (path, why), file=out)
            found += bags
        elif given.endswith('.bag.active'):
            print('export: %s: not closed: %s' % (given, NOT_CLOSED), file=err)
            failed += 1
        elif not os.path.isfile(given):
            print('export: %s: no such bag' % given, file=err)
            failed += 1
        else:
            explicit.append(given)
    for path in explicit + found:
        output = args.output or os.path.dirname(os.path.abspath(path))
        progress = None if args.quiet else Progress(os.path.basename(path), err)
        try:
            written = export_bag(path, output, args.format, args.camera_poses, settings, progress)
        except ExportError as error:
            if path in explicit:
                print('export: %s: %s' % (path, error), file=err)
                failed += 1
            else:
                print('%s: skipped: %s' % (path, error), file=out)
            continue
        except Exception as error:     # rosbag's errors: a truncated or unindexed bag
            print('export: %s: cannot be read (%s: %s); if it was not closed, `rosbag reindex` a copy'
                  % (path, type(error).__name__, error), file=err)
            failed += 1
            continue
        print('%s: %s' % (path, ', '.join(written)), file=out)
    return 1 if failed else 0
