"""The built-in fusion's bookkeeping, without ROS: measurement gates, differential inputs, time
stepping and which tags publish on a tick — robot_localization's rules for this configuration
(docs/fusion.md) over a FilterBank of every tag.

Per tag, as robot_localization does per node: measurements wait in a queue until the tick at or after
their stamp; each one predicts the filter from its time T_f to the stamp (none if the stamp is not
later), then corrects; T_f never moves back. A tag publishes when T_f advanced past its last output,
stamped T_f; at most once per tick.

Departures (all documented in the package README):
- a tag is published only at the times of the images that measured it (as robot_localization with
  a sensor_timeout above the cameras' latency), never predicted past them: a prediction between two
  images goes on at full speed past a robot that stopped dead (4–5 mm at 0.13 m/s, half a frame
  ahead), the largest errors the fusion had. Each image time is published, also when a busy
  machine delivers several images of a tag within one tick. robot_localization with its default
  sensor_timeout instead moves the filter to `now` when no image is queued, and then fuses the images that arrive
  late (camera latency is well over one 30 Hz tick) as if they had been taken at `now`: its pose
  trails the truth by the latency. Here a late image is fused at its own time;
- an absolute measurement older than the filter's time (it arrived after a newer image of another
  camera) is carried forward to that time with the filter's velocity before it is fused;
- physically impossible measurements are rejected (robot_localization's rejection thresholds are
  off in this configuration): an absolute pose farther from the prediction than jump_distance +
  max_speed × (time since a camera last saw the tag where its track is) — a misread tag ID that puts a tag on
  another robot — and a differential velocity above max_speed or max_turn_rate. After
  RESTART_AFTER such poses in a row that agree with each other, each within RESTART_GAP of the one
  before (the robot really is elsewhere: a camera's stream, not stray input), the tag starts again
  at the newest one — if two cameras saw it there, or no camera has seen it where the track is for
  stale_timeout (a differential camera's poses count for both: its calibration puts them in the
  same world frame, within millimetres). One publisher alone — a misread in one camera, a stray or
  replayed stream — cannot move a robot that another camera still sees;
- a tag starts at its first absolute measurement (robot_localization would start a tag first seen
  by a differential camera at the origin), as a tentative track that is not published: an absolute
  pose of a later image within reach confirms it; without one within `confirm_timeout` the track is
  dropped (one misread or injected message never becomes a robot);
- a tag no camera has seen for `stale_timeout` stops drifting: velocities and accelerations go to
  zero, the pose stays, its covariance keeps growing with Q·Δt, and it is published at every tick,
  stamped with the tick time; after `forget_timeout` without a measurement it is dropped and no
  longer published (a consumer then keeps its last pose, as the ARGoS plugin does);
- measurements of tags the engine does not serve are refused;
- a differential camera's displacement is turned into the body frame with the filter's heading
  rather than that camera's previous one, so that without the absolute camera the dead-reckoned path
  follows the cameras' positions instead of bending with a heading error;
- duplicate stamps on a differential topic (Δt = 0) are skipped instead of fusing infinities.
"""
import collections

import numpy as np

from tycho_common.checks import Problem, listed, positive_semidefinite_3x3
from tycho_fusion.filter import POSE, VELOCITY, VX, VY, VYAW, X, Y, YAW, FilterBank, wrap

RESTART_AFTER = 8          # consecutive rejected poses after which a tag starts again
RESTART_GAP = 0.5          # s: the most time between two of them (a camera's stream, not stray input)
# Rejection of impossible measurements (a misread tag ID puts a tag on another robot); the unit tests'
# known inputs (a 0.5 m/s motion) need max_speed 0.5.
JUMP_DISTANCE = 0.05       # m
MAX_SPEED = 0.2            # m/s (an e-puck's top speed is 0.13)
MAX_TURN_RATE = 10.0       # rad/s
CONFIRM_TIMEOUT = 0.5      # s a new track may wait for the pose that confirms it
FORGET_TIMEOUT = 10.0      # s without a measurement after which a tag is no longer published
Estimate = collections.namedtuple('Estimate', 'tag_id stamp state covariance stale')


def _rank_in_runs(sorted_keys):
    """Position of each element within its run of equal keys (0 for the first of a run)."""
    index = np.arange(len(sorted_keys))
    first = np.ones(len(sorted_keys), bool)
    first[1:] = sorted_keys[1:] != sorted_keys[:-1]
    return index - np.maximum.accumulate(np.where(first, index, 0))


#: Measurements waiting for their tick, one record each: time, seq (arrival order), row (tag), sensor, group
#: (sensors fused alike), absolute, z and R over the sensor's (x, y, yaw) or (vx, vy, vyaw), and
#: half_turn (differential only). One structured array: selecting from it is one numpy call.
_PENDING = np.dtype([('time', 'f8'), ('seq', 'i8'), ('row', 'i8'), ('sensor', 'i8'), ('group', 'i8'), ('absolute', '?'),
                     ('z', 'f8', (3,)), ('R', 'f8', (3, 3)), ('half_turn', 'f8')])


class Tracks(object):
    """Every tag's track, one array per field over the tags (row k: tag_ids[k]). Each field is
    declared once, with its shape per tag and its value for a tag without a track; reset(rows) puts
    every field of those rows back to it. (The filter's state and covariance are the FilterBank's.)"""

    def __init__(self, tags, sensors):
        self.fields = (
            ('initialised', (), False),         # started, at its first absolute pose
            ('confirmed', (), False),           # an absolute pose of a later image agreed: published
            ('started_at', (), -np.inf),        # tick time at which the tentative track started
            ('frozen', (), False),              # stale: no camera saw it for stale_timeout
            ('filter_time', (), 0.0),           # time of the filter's state
            ('last_output', (), -np.inf),       # stamp of the last published estimate
            ('last_measurement', (), -np.inf),  # stamp of the newest measurement fused
            ('last_pose_time', (), -np.inf),    # stamp of the newest absolute pose accepted
            ('last_seen_here', (), -np.inf),    # stamp of the newest pose of any camera where the track is
            # Rejected poses that agree with each other: where the last was, when, how many in a row,
            # and the sensors they came from (bit k: sensor k).
            ('candidate', (2,), 0.0),
            ('candidate_time', (), -np.inf),
            ('candidate_count', (), 0),
            ('candidate_sensors', (), 0),
            # Per input topic: the last accepted stamp, and a differential input's previous pose.
            ('last_stamp', (sensors,), -np.inf),
            ('previous_stamp', (sensors,), np.nan),
            ('previous_pose', (sensors, 3), 0.0),
            ('previous_covariance', (sensors, 3, 3), 0.0),
        )
        for name, shape, empty in self.fields:
            setattr(self, name, np.full((tags,) + shape, empty, type(empty)))

    def reset(self, rows):
        for name, _, empty in self.fields:
            getattr(self, name)[rows] = empty


class FusionEngine(object):
    """All tags of one fusion: add() measurements as they arrive, tick() at the output frequency."""

    def __init__(self, config, tag_ids, stale_timeout=1.0, jump_distance=JUMP_DISTANCE, max_speed=MAX_SPEED,
                 max_turn_rate=MAX_TURN_RATE, confirm_timeout=CONFIRM_TIMEOUT, forget_timeout=FORGET_TIMEOUT):
        self.config = config
        self.tag_ids = list(tag_ids)
        n = len(self.tag_ids)
        self.bank = FilterBank(n, config.process_noise, config.initial_covariance)
        self.stale_timeout, self.confirm_timeout, self.forget_timeout = stale_timeout, confirm_timeout, forget_timeout
        self.jump_distance, self.max_speed, self.max_turn_rate = jump_distance, max_speed, max_turn_rate
        self.tracks = Tracks(n, len(config.sensors))
        self.rejected = 0
        self.pending = np.zeros(0, _PENDING)
        self._queued = []         # record arrays added since the last tick, joined to `pending` there
        self._between = []        # Estimates at the earlier image times of a tick (_fuse)
        self._seq = 0
        sensors = config.sensors
        self._row_of = np.full(max(self.tag_ids, default=0) + 1, -1, np.int64)
        self._row_of[self.tag_ids] = np.arange(n)
        self._differential = np.array([sensor.differential for sensor in sensors])
        self._topics = np.array([sensor.topic for sensor in sensors], object)
        # Sensors with the same kind and fused positions are corrected together.
        kinds = {}
        self._group = np.array([kinds.setdefault((sensor.differential, sensor.pose_positions), len(kinds))
                                for sensor in sensors])
        self._group_positions = [positions for _, positions in kinds]
        self._group_indices = [tuple((VELOCITY if differential else POSE)[k] for k in positions)
                               for differential, positions in kinds]
        self._group_absolute = [not differential for differential, _ in kinds]

    @classmethod
    def from_params(cls, config, params):
        """The engine of tycho_fusion.config.FUSION_PARAMS `params` (read and checked)."""
        return cls(config, [int(t) for t in params['tags']], params['stale_timeout'], params['jump_distance'],
                   params['max_speed'], params['max_turn_rate'], params['confirm_timeout'], params['forget_timeout'])

    def add(self, sensor_index, tag_id, stamp, frame_id, x, y, yaw, covariance):
        """Queues one pose (covariance: 3 × 3 of x, y, yaw). Returns the problem text of a dropped
        measurement, else None."""
        problems = self.add_batch([sensor_index], [tag_id], [stamp], [frame_id], [x], [y], [yaw], [covariance])
        return problems[0].text if problems else None

    def add_batch(self, sensors, tag_ids, stamps, frame_ids, x, y, yaw, covariances):
        """Queues odometry poses (k of each; covariances (k, 3, 3) of x, y, yaw), in arrival order.
        Returns the Problems of the dropped ones. All at once with numpy: the fusion takes up to
        2250 a second."""
        tag_ids = np.asarray(tag_ids, np.int64).reshape(-1)
        rows = np.full(len(tag_ids), -1, np.int64)
        known = (tag_ids >= 0) & (tag_ids < len(self._row_of))
        rows[known] = self._row_of[tag_ids[known]]
        served = rows >= 0
        problems = [Problem('tag not served', 'tag %s not served by this fusion (~tags); ignored'
                            % listed(tag_ids[~served].tolist()))] if not served.all() else []
        sensors, rows = np.asarray(sensors, np.int64)[served], rows[served]
        stamps = np.asarray(stamps, np.float64)[served]
        poses = np.stack([np.asarray(x, np.float64), np.asarray(y, np.float64), np.asarray(yaw, np.float64)],
                         -1)[served]
        covariances = np.asarray(covariances, np.float64).reshape(-1, 3, 3)[served]
        frames = np.array(list(frame_ids), object)[served]
        # A topic's messages in one batch are taken in turn: each is checked against the one before.
        keys = sensors * len(self.tag_ids) + rows
        order = np.argsort(keys, kind='stable')
        turn = np.empty(len(keys), np.int64)
        turn[order] = _rank_in_runs(keys[order])
        for k in range(int(turn.max()) + 1 if len(keys) else 0):
            chosen = np.flatnonzero(turn == k)
            problems += self._add_distinct(sensors[chosen], rows[chosen], stamps[chosen], frames[chosen],
                                           poses[chosen], covariances[chosen])
        return problems

    def _add_distinct(self, sensors, rows, stamps, frames, poses, covariances):
        """add_batch for messages of distinct topics."""
        problems = []

        def drop(mask, kind, text):
            for k in np.flatnonzero(mask):
                problems.append(Problem(kind, text(k)))
            return ~mask

        topic = self._topics[sensors]
        ok = drop(~(stamps > 0), 'stamp zero', lambda k: '%s: stamp 0 (unset); ignored' % topic[k])
        ok &= drop(ok & ~np.isfinite(poses).all(axis=1), 'pose not finite', lambda k: '%s tag %d: pose not '
                   'finite; ignored' % (topic[k], self.tag_ids[rows[k]]))
        ok &= drop(ok & ~positive_semidefinite_3x3(covariances), 'covariance not PSD', lambda k: '%s tag %d: '
                   'covariance not finite, symmetric and positive semi-definite; ignored'
                   % (topic[k], self.tag_ids[rows[k]]))
        ok &= drop(ok & (frames != self.config.world_frame), 'wrong frame', lambda k: '%s tag %d: frame %r is '
                   'not %r; ignored' % (topic[k], self.tag_ids[rows[k]], frames[k], self.config.world_frame))
        last = self.tracks.last_stamp[rows, sensors]
        ok &= drop(ok & (stamps < last), 'older stamp', lambda k: '%s tag %d: stamp %.3f older than the previous '
                   '%.3f; ignored' % (topic[k], self.tag_ids[rows[k]], stamps[k], last[k]))
        self.tracks.last_stamp[rows[ok], sensors[ok]] = stamps[ok]
        differential = self._differential[sensors]

        # Differential inputs: the motion since the same topic's previous pose.
        d = np.flatnonzero(ok & differential)
        ds, dr = sensors[d], rows[d]
        previous_stamp = self.tracks.previous_stamp[dr, ds]
        previous_pose = self.tracks.previous_pose[dr, ds]
        previous_covariance = self.tracks.previous_covariance[dr, ds]
        self.tracks.previous_stamp[dr, ds] = stamps[d]
        self.tracks.previous_pose[dr, ds] = poses[d]
        self.tracks.previous_covariance[dr, ds] = covariances[d]
        self._witness(dr, ds, poses[d, :2], stamps[d])
        with np.errstate(invalid='ignore', divide='ignore'):
            dt = stamps[d] - previous_stamp                       # NaN without a previous pose
            moved = dt > 0
            # Motion per second in the world frame; it is turned into the body frame with the
            # filter's own heading, half-way through the turn, when fused (robot_localization uses
            # this camera's previous heading: its heading error bends the dead-reckoned path).
            turned = wrap(poses[d, 2] - previous_pose[:, 2])
            velocity = np.stack([(poses[d, 0] - previous_pose[:, 0]) / dt,
                                 (poses[d, 1] - previous_pose[:, 1]) / dt, turned / dt], -1)
        speed = np.hypot(velocity[:, 0], velocity[:, 1])
        impossible = moved & ((speed > self.max_speed) | (np.abs(velocity[:, 2]) > self.max_turn_rate))
        self.rejected += int(np.sum(impossible))
        for k in np.flatnonzero(impossible):
            problems.append(Problem('implausible motion', '%s tag %d: implausible motion (%.2f m/s, %.1f rad/s) '
                                    'since its previous pose; a misread tag? Ignored'
                                    % (topic[d[k]], self.tag_ids[dr[k]], speed[k], velocity[k, 2])))
        use = moved & ~impossible
        # robot_localization's (C_cur + C_prev)·Δt.
        self._queue(stamps[d][use], dr[use], ds[use], self._group[ds[use]], False, velocity[use],
                    (covariances[d][use] + previous_covariance[use]) * dt[use, None, None], turned[use] / 2)

        # Absolute inputs.
        a = ok & ~differential
        self._queue(stamps[a], rows[a], sensors[a], self._group[sensors[a]], True, poses[a], covariances[a],
                    np.zeros(int(np.sum(a))))
        return problems

    def _queue(self, times, rows, sensors, groups, absolute, z, R, half_turn):
        if not len(times):
            return
        entries = np.empty(len(times), _PENDING)
        entries['time'], entries['row'], entries['sensor'] = times, rows, sensors
        entries['group'], entries['absolute'] = groups, absolute
        entries['seq'] = self._seq + np.arange(len(times))
        entries['z'], entries['R'], entries['half_turn'] = z, R, half_turn
        self._seq += len(times)
        self._queued.append(entries)

    def tick(self, now):
        """Processes what is due at `now`; returns the Estimates to publish (confirmed tags only)."""
        if self._queued:
            self.pending = np.concatenate([self.pending] + self._queued)
            self._queued = []
        if len(self.pending) and self.pending['time'].min() <= now:
            due_now = self.pending['time'] <= now
            due, self.pending = self.pending[due_now], self.pending[~due_now]
            self._fuse(due, now)
        out, self._between = self._between, []
        unconfirmed = self.tracks.initialised & ~self.tracks.confirmed & (now - self.tracks.started_at > self.confirm_timeout)
        forgotten = self.tracks.initialised & (now - self.tracks.last_measurement > self.forget_timeout)
        if np.any(unconfirmed | forgotten):
            self._drop(np.flatnonzero(unconfirmed | forgotten))
        going_stale = self.tracks.initialised & ~self.tracks.frozen & (now - self.tracks.last_measurement > self.stale_timeout)
        if np.any(going_stale):
            self.bank.freeze(np.flatnonzero(going_stale))
            self.tracks.frozen |= going_stale
        published = self.tracks.initialised & self.tracks.confirmed
        advanced = published & (self.tracks.filter_time > self.tracks.last_output)
        for row in np.flatnonzero(advanced):
            self.tracks.last_output[row] = self.tracks.filter_time[row]
            out.append(Estimate(self.tag_ids[row], float(self.tracks.filter_time[row]), self.bank.x[row].copy(),
                                self.bank.P[row].copy(), bool(self.tracks.frozen[row])))
        # A tag that no camera sees any more (frozen) is held in place at `now`, once per tick (0.9: a
        # timer tick that comes a little early still counts as a whole period).
        held = published & ~advanced & self.tracks.frozen & (now - self.tracks.last_output >= 0.9 / self.config.frequency)
        rows = np.flatnonzero(held)
        if len(rows):
            times = np.full(len(rows), float(now))
            states, covariances = self.bank.predicted(rows, times - self.tracks.filter_time[rows])
            self.tracks.last_output[rows] = times
            out += [Estimate(self.tag_ids[row], float(t), x, P, bool(self.tracks.frozen[row]))
                    for row, t, x, P in zip(rows, times, states, covariances)]
        return out

    def status(self):
        """(IDs tracked and seen, IDs tracked but stale): the confirmed tags."""
        tracked = self.tracks.initialised & self.tracks.confirmed
        return ([self.tag_ids[r] for r in np.flatnonzero(tracked & ~self.tracks.frozen)],
                [self.tag_ids[r] for r in np.flatnonzero(tracked & self.tracks.frozen)])

    def reset(self):
        """Forgets every track and every queued measurement (the clock went back)."""
        self._drop(np.arange(len(self.tag_ids)))
        self.pending, self._queued = np.zeros(0, _PENDING), []

    def _drop(self, rows):
        """Tags `rows` are no longer tracked: not published until a new track starts and is confirmed."""
        self.tracks.reset(rows)
        self.bank.reset(rows)

    def _fuse(self, due, now):
        """Predicts and corrects the filters with the measurements `due` (pending records) at tick `now`."""
        # Per tag in time order; equal stamps: velocities first, then the absolute pose, so the pose of
        # an image time is the absolute camera's (robot_localization leaves that order undefined).
        due = self._start_tags(due[np.lexsort((due['seq'], due['absolute'], due['time'], due['row']))], now)
        if not len(due):
            return
        rank = _rank_in_runs(due['row'])
        # The state after the last measurement of one image time, when the same tag has later ones in
        # this tick, is an output of its own (tick() publishes the final one).
        later = np.zeros(len(due), bool)
        later[:-1] = (due['row'][1:] == due['row'][:-1]) & (due['time'][1:] > due['time'][:-1])
        # Round r fuses every tag's r-th measurement: one vectorised step per round.
        for r in range(int(rank.max()) + 1):
            batch = due[rank == r]
            rows, times = batch['row'], batch['time']
            step = times - self.tracks.filter_time[rows]
            moving = step > 0
            if np.any(moving):
                self.bank.predict(rows[moving], step[moving])
            self.tracks.filter_time[rows] = np.maximum(self.tracks.filter_time[rows], times)
            self.tracks.last_measurement[rows] = np.maximum(self.tracks.last_measurement[rows], times)
            self.tracks.frozen[rows] = False
            groups = batch['group']
            for group in np.unique(groups):
                same = groups == group
                self._correct_group(group, batch if same.all() else batch[same])
            self._keep_between(batch['row'][later[rank == r]])

    def _keep_between(self, rows):
        """Keeps the estimates of confirmed tags `rows` at their filter times, if not yet published."""
        rows = rows[self.tracks.confirmed[rows] & (self.tracks.filter_time[rows] > self.tracks.last_output[rows])]
        self.tracks.last_output[rows] = self.tracks.filter_time[rows]
        self._between += [Estimate(self.tag_ids[row], float(self.tracks.filter_time[row]), self.bank.x[row].copy(),
                                   self.bank.P[row].copy(), False) for row in rows]

    def _correct_group(self, group, members):
        positions, indices = list(self._group_positions[group]), self._group_indices[group]
        rows = members['row']
        z = members['z'][:, positions]
        R = members['R'][:, positions][:, :, positions]
        if self._group_absolute[group]:
            times = members['time']
            z, R = self._carried_forward(rows, indices, z, R, self.tracks.filter_time[rows] - times)
            keep = self._plausible(rows, indices, z, times, members['sensor'])
            if not np.all(keep):
                rows, z, R, times = rows[keep], z[keep], R[keep], times[keep]
            if not len(rows):
                return
            self.tracks.last_pose_time[rows] = np.maximum(self.tracks.last_pose_time[rows], times)
            self.tracks.last_seen_here[rows] = np.maximum(self.tracks.last_seen_here[rows], times)
        elif VX in indices and VY in indices:
            z, R = self._to_body_frame(rows, indices, z, R, members['half_turn'])
        self.bank.correct(rows, indices, z, R, [k for k, i in enumerate(indices) if i == YAW])

    def _witness(self, rows, sensors, xy, stamps):
        """What a differential camera's poses (`xy` at `stamps`) say of where each tag is: one within
        reach of the track's position confirms the track there; one within reach of a run of rejected
        poses (a restart candidate) counts as a second camera seeing the tag at its new place."""
        started = self.tracks.initialised[rows]
        reach = self.jump_distance + self.max_speed * np.abs(stamps - self.tracks.filter_time[rows])
        here = started & (np.hypot(*(xy - self.bank.x[rows][:, [X, Y]]).T) <= reach)
        np.maximum.at(self.tracks.last_seen_here, rows[here], stamps[here])   # a tag may come from several cameras
        gap = np.abs(stamps - self.tracks.candidate_time[rows])
        there = (started & (self.tracks.candidate_count[rows] > 0) & (gap <= RESTART_GAP)
                 & (np.hypot(*(xy - self.tracks.candidate[rows]).T) <= self.jump_distance + self.max_speed * gap))
        np.bitwise_or.at(self.tracks.candidate_sensors, rows[there], np.left_shift(1, sensors[there]))

    def _to_body_frame(self, rows, indices, z, R, half_turn):
        """World-frame velocities (and their covariances) in each tag's body frame, taken half-way
        through the measured turn (no chord effect)."""
        a, b = indices.index(VX), indices.index(VY)
        yaw = self.bank.x[rows, YAW] - np.asarray(half_turn)
        c, s = np.cos(yaw), np.sin(yaw)
        z = z.copy()
        z[:, a], z[:, b] = c * z[:, a] + s * z[:, b], -s * z[:, a] + c * z[:, b]
        turn = np.empty((len(rows), len(indices), len(indices)))
        turn[:] = np.eye(len(indices))
        turn[:, a, a], turn[:, a, b], turn[:, b, a], turn[:, b, b] = c, s, -s, c
        return z, turn @ R @ turn.transpose(0, 2, 1)

    def _carried_forward(self, rows, indices, z, R, lag):
        """Absolute measurements taken `lag` s before their filter's time (they arrived after a newer
        image of another camera) moved to that time with the filter's own velocity, their variance
        grown by Q·lag. robot_localization fuses them unmoved: a pose from 100 ms ago pulls a moving
        robot back by its speed × 100 ms."""
        lagging = lag > 0
        if not np.any(lagging):
            return z, R
        full = np.zeros((len(rows), 3))
        full[:, [POSE.index(i) for i in indices]] = z
        x = self.bank.x[rows]
        c, s = np.cos(x[:, YAW]), np.sin(x[:, YAW])
        dt = np.where(lagging, lag, 0.0)
        full[:, 0] += (c * x[:, VX] - s * x[:, VY]) * dt
        full[:, 1] += (s * x[:, VX] + c * x[:, VY]) * dt
        full[:, 2] += x[:, VYAW] * dt
        q = self.config.process_noise[np.ix_(indices, indices)]
        return full[:, [POSE.index(i) for i in indices]], R + q[None] * dt[:, None, None]

    def _plausible(self, rows, indices, z, times, sensors):
        """Which absolute poses are within reach of their tag's prediction (a kept pose of a later
        image confirms a tentative track); a tag whose poses were rejected RESTART_AFTER times in a
        row, each within reach of the one before, starts again at this one if two sensors gave them or
        none confirmed the track for stale_timeout."""
        if X not in indices or Y not in indices:
            return np.ones(len(rows), bool)
        x = self.bank.x[rows]
        xy = z[:, [indices.index(X), indices.index(Y)]]
        distance = np.hypot(xy[:, 0] - x[:, X], xy[:, 1] - x[:, Y])
        # How far the robot may have gone since a camera last saw it where the track is.
        reach = self.jump_distance + self.max_speed * np.maximum(times - self.tracks.last_seen_here[rows], 0.0)
        keep = distance <= reach
        self.tracks.confirmed[rows[keep & (times > self.tracks.last_pose_time[rows])]] = True
        self.rejected += int(np.sum(~keep))
        from_candidate = np.hypot(*(xy - self.tracks.candidate[rows]).T)
        gap = times - self.tracks.candidate_time[rows]
        agrees = (gap >= 0) & (gap <= RESTART_GAP) & (from_candidate <= self.jump_distance + self.max_speed * gap)
        self.tracks.candidate_count[rows] = np.where(keep, 0, np.where(agrees, self.tracks.candidate_count[rows] + 1, 1))
        bit = np.left_shift(1, sensors)
        self.tracks.candidate_sensors[rows] = np.where(keep, 0, np.where(agrees, self.tracks.candidate_sensors[rows] | bit,
                                                                         bit))
        rejected = rows[~keep]
        self.tracks.candidate[rejected], self.tracks.candidate_time[rejected] = xy[~keep], times[~keep]
        mask = self.tracks.candidate_sensors[rows]
        two_sensors = (mask & (mask - 1)) != 0
        unconfirmed = times - self.tracks.last_seen_here[rows] >= self.stale_timeout
        restart = ~keep & (self.tracks.candidate_count[rows] >= RESTART_AFTER) & (two_sensors | unconfirmed)
        if np.any(restart):
            rows_restart = rows[restart]
            self.bank.initialise(rows_restart, z[restart][:, [indices.index(i) for i in POSE]],
                                 np.tile(np.eye(3) * 1e-6, (len(rows_restart), 1, 1)))
            self.tracks.candidate_count[rows_restart] = self.tracks.candidate_sensors[rows_restart] = 0
            self.tracks.confirmed[rows_restart] = True       # RESTART_AFTER poses agreeing confirm it
            self.tracks.last_pose_time[rows_restart] = self.tracks.last_seen_here[rows_restart] = times[restart]
        return keep

    def _start_tags(self, due, now):
        """`due` (sorted by tag) without what comes before each new tag's first absolute pose, that
        pose starting the tag as a tentative track at tick `now` (earlier differential measurements
        carry no position)."""
        new = ~self.tracks.initialised[due['row']]
        if not np.any(new):
            return due
        keep = ~new
        full_pose = [self._group_absolute[g] and self._group_indices[g] == POSE for g in range(len(self._group_indices))]
        for k in np.flatnonzero(new):
            entry = due[k]
            row = entry['row']
            if self.tracks.initialised[row] or not (entry['absolute'] and full_pose[entry['group']]):
                # Measurements after the starting pose are fused as usual.
                keep[k] = bool(self.tracks.initialised[row])
                continue
            self.bank.initialise([row], entry['z'][None], entry['R'][None])
            self.tracks.initialised[row] = True
            self.tracks.started_at[row] = now
            self.tracks.filter_time[row] = self.tracks.last_measurement[row] = entry['time']
            self.tracks.last_pose_time[row] = self.tracks.last_seen_here[row] = entry['time']
        return due[keep]
