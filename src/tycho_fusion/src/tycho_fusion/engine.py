"""The built-in fusion's bookkeeping, without ROS: measurement gates, differential inputs, time
stepping and which tags publish on a tick — robot_localization's rules for this configuration
(spec robot-localization-ukf.md §2.4, §2.5, §5, §6, §7.2) over a FilterBank of every tag.

Per tag, as robot_localization does per node: measurements wait in a queue until the tick at or after
their stamp; each one predicts the filter from its time T_f to the stamp (none if the stamp is not
later), then corrects; T_f never moves back. A tag publishes when T_f advanced past its last output,
stamped T_f; at most once per tick.

Departures (all documented in the package README):
- between images the tick publishes predictions on the images' time line: at one output period
  after the last output, at most EXTRAPOLATION periods beyond the newest image, without moving the
  filter. robot_localization instead moves the filter to `now` when no image is queued, and then
  fuses the images that arrive late (camera latency is well over one 30 Hz tick) as if they had
  been taken at `now`: its pose trails the truth by the latency. Here a late image is fused at its
  own time, and the output stays 30 Hz and about one camera latency behind `now`;
- an absolute measurement older than the filter's time (it arrived after a newer image of another
  camera) is carried forward to that time with the filter's velocity before it is fused;
- physically impossible measurements are rejected (robot_localization's rejection thresholds are
  off in this configuration): an absolute pose farther from the prediction than jump_distance +
  max_speed × (time since the tag's last accepted pose) — a misread tag ID that puts a tag on
  another robot — and a differential velocity above max_speed or max_turn_rate. After
  RESTART_AFTER such poses in a row the tag starts again at the newest one;
- a tag starts at its first absolute measurement (robot_localization would start a tag first seen
  by a differential camera at the origin);
- a tag no camera has seen for `stale_timeout` stops drifting: velocities and accelerations go to
  zero, the pose stays, its covariance keeps growing with Q·Δt, and it is published at every tick,
  stamped with the tick time;
- a differential camera's displacement is turned into the body frame with the filter's heading
  rather than that camera's previous one, so that without the absolute camera the dead-reckoned path
  follows the cameras' positions instead of bending with a heading error;
- duplicate stamps on a differential topic (Δt = 0) are skipped instead of fusing infinities.
"""
import collections
import math

import numpy as np

from tycho_fusion.filter import POSE, VELOCITY, VX, VY, VYAW, X, Y, YAW, FilterBank

EXTRAPOLATION = 2          # output periods a prediction may reach beyond the newest image
RESTART_AFTER = 8          # consecutive rejected poses after which a tag starts again
Estimate = collections.namedtuple('Estimate', 'tag_id stamp state covariance stale')
_Entry = collections.namedtuple('_Entry', 'time seq absolute indices z R half_turn')


class FusionEngine(object):
    """All tags of one fusion: add() measurements as they arrive, tick() at the output frequency."""

    def __init__(self, config, tag_ids, stale_timeout=1.0, jump_distance=0.05, max_speed=0.5, max_turn_rate=10.0):
        self.config = config
        self.tag_ids = list(tag_ids)
        self.row = {tag: i for i, tag in enumerate(self.tag_ids)}
        n = len(self.tag_ids)
        self.bank = FilterBank(n, config.process_noise, config.initial_covariance)
        self.stale_timeout = stale_timeout
        self.jump_distance, self.max_speed, self.max_turn_rate = jump_distance, max_speed, max_turn_rate
        self.last_pose_time = np.full(n, -np.inf)
        self.rejected_in_a_row = np.zeros(n, int)
        self.rejected = 0
        self.filter_time = np.zeros(n)
        self.initialised = np.zeros(n, bool)
        self.frozen = np.zeros(n, bool)
        self.last_output = np.full(n, -np.inf)
        self.last_measurement = np.full(n, -np.inf)
        self.queues = [[] for _ in range(n)]
        self._seq = 0
        self._last_stamp = {}     # (sensor index, tag) → last accepted stamp
        self._previous = {}       # (sensor index, tag) → (stamp, x, y, yaw, covariance) for differentials

    def add(self, sensor_index, tag_id, stamp, frame_id, x, y, yaw, covariance):
        """Queues one odometry pose (covariance: 3 × 3 of x, y, yaw, nested sequences). Returns a
        problem text for a dropped message, else None. Called for every message: plain Python,
        no numpy."""
        sensor = self.config.sensors[sensor_index]
        if stamp <= 0:
            return '%s: stamp 0 (unset); ignored' % sensor.topic
        key = (sensor_index, tag_id)
        last = self._last_stamp.get(key)
        if last is not None and stamp < last:
            return '%s tag %d: stamp %.3f older than the previous %.3f; ignored' % (sensor.topic, tag_id, stamp, last)
        self._last_stamp[key] = stamp
        values = (x, y, yaw) + tuple(covariance[0]) + tuple(covariance[1]) + tuple(covariance[2])
        if not all(map(math.isfinite, values)):
            return '%s tag %d: pose or covariance not finite; ignored' % (sensor.topic, tag_id)
        positions = sensor.pose_positions
        if sensor.differential:
            previous = self._previous.get(key)
            self._previous[key] = (stamp, x, y, yaw, covariance)
            if previous is None:
                return None
            dt = stamp - previous[0]
            if dt <= 0:
                return None
            # Motion per second in the world frame; it is turned into the body frame with the
            # filter's own heading, half-way through the turn, when fused (robot_localization uses
            # this camera's previous heading: its heading error bends the dead-reckoned path).
            turn = math.remainder(yaw - previous[3], 2 * math.pi)
            velocity = ((x - previous[1]) / dt, (y - previous[2]) / dt, turn / dt)
            if math.hypot(velocity[0], velocity[1]) > self.max_speed or abs(velocity[2]) > self.max_turn_rate:
                self.rejected += 1
                return '%s tag %d: implausible motion (%.2f m/s, %.1f rad/s) since its previous pose; ' \
                    'a misread tag? Ignored' % (sensor.topic, tag_id, math.hypot(velocity[0], velocity[1]), velocity[2])
            # robot_localization's (C_cur + C_prev)·Δt.
            R = [[(covariance[a][b] + previous[4][a][b]) * dt for b in positions] for a in positions]
            self._queue(tag_id, stamp, False, tuple(VELOCITY[k] for k in positions),
                        [velocity[k] for k in positions], R, turn / 2)
        else:
            if frame_id != self.config.world_frame:
                return '%s tag %d: frame %r is not %r; ignored' % (sensor.topic, tag_id, frame_id,
                                                                    self.config.world_frame)
            pose = (x, y, yaw)
            self._queue(tag_id, stamp, True, tuple(POSE[k] for k in positions), [pose[k] for k in positions],
                        [[covariance[a][b] for b in positions] for a in positions])
        return None

    def _queue(self, tag_id, stamp, absolute, indices, z, R, half_turn=0.0):
        self._seq += 1
        self.queues[self.row[tag_id]].append(_Entry(stamp, self._seq, absolute, indices, z, R, half_turn))

    def tick(self, now):
        """Processes what is due at `now`; returns the Estimates to publish."""
        due = []
        for row, queue in enumerate(self.queues):
            # Equal stamps: velocities first, then the absolute pose, so the pose of an image time is
            # the absolute camera's (robot_localization leaves the order of equal stamps undefined).
            ready = sorted((e for e in queue if e.time <= now), key=lambda e: (e.time, e.absolute, e.seq))
            if ready:
                self.queues[row] = [e for e in queue if e.time > now]
            due.append(ready)
        self._start_tags(due)
        rounds = max((len(entries) for entries in due), default=0)
        for r in range(rounds):
            batch = [(row, entries[r]) for row, entries in enumerate(due) if len(entries) > r]
            rows = np.array([row for row, _ in batch])
            times = np.array([entry.time for _, entry in batch])
            self.bank.predict(rows, times - self.filter_time[rows])
            self.filter_time[rows] = np.maximum(self.filter_time[rows], times)
            self.last_measurement[rows] = np.maximum(self.last_measurement[rows], times)
            self.frozen[rows] = False
            groups = {}
            for row, entry in batch:
                groups.setdefault(entry.indices, []).append((row, entry))
            for indices, members in groups.items():
                angles = [k for k, i in enumerate(indices) if i == YAW]
                member_rows = np.array([row for row, _ in members])
                z = np.array([e.z for _, e in members], np.float64)
                R = np.array([e.R for _, e in members], np.float64)
                if not members[0][1].absolute and VX in indices and VY in indices:
                    z, R = self._to_body_frame(member_rows, indices, z, R, [e.half_turn for _, e in members])
                if members[0][1].absolute:
                    times = np.array([e.time for _, e in members])
                    z, R = self._carried_forward(member_rows, indices, z, R, self.filter_time[member_rows] - times)
                    keep = self._plausible(member_rows, indices, z, times)
                    member_rows, z, R = member_rows[keep], z[keep], R[keep]
                    if not len(member_rows):
                        continue
                    self.last_pose_time[member_rows] = np.maximum(self.last_pose_time[member_rows], times[keep])
                self.bank.correct(member_rows, indices, z, R, angles)
        going_stale = self.initialised & ~self.frozen & (now - self.last_measurement > self.stale_timeout)
        if np.any(going_stale):
            self.bank.freeze(np.flatnonzero(going_stale))
            self.frozen |= going_stale
        out = []
        advanced = self.initialised & (self.filter_time > self.last_output)
        for row in np.flatnonzero(advanced):
            self.last_output[row] = self.filter_time[row]
            out.append(Estimate(self.tag_ids[row], float(self.filter_time[row]), self.bank.x[row].copy(),
                                self.bank.P[row].copy(), bool(self.frozen[row])))
        period = self.config.sensor_timeout
        # 0.9: a timer tick that comes a little early still counts as a whole period.
        due_output = self.initialised & ~advanced & (now - self.last_output >= 0.9 * period)
        # Predictions continue the images' time line; a tag that no camera sees any more (frozen) is
        # held in place at `now`.
        target = np.where(self.frozen, now, self.last_output + period)
        reachable = self.frozen | (target - self.filter_time <= EXTRAPOLATION * period + 1e-9)
        rows = np.flatnonzero(due_output & reachable & (target <= now + 1e-9))
        if len(rows):
            times = target[rows]
            states, covariances = self.bank.predicted(rows, times - self.filter_time[rows])
            self.last_output[rows] = times
            out += [Estimate(self.tag_ids[row], float(t), x, P, bool(self.frozen[row]))
                    for row, t, x, P in zip(rows, times, states, covariances)]
        return out

    def _to_body_frame(self, rows, indices, z, R, half_turn):
        """World-frame velocities (and their covariances) in each tag's body frame, taken half-way
        through the measured turn (no chord effect)."""
        a, b = indices.index(VX), indices.index(VY)
        yaw = self.bank.x[rows, YAW] - np.asarray(half_turn)
        c, s = np.cos(yaw), np.sin(yaw)
        z = z.copy()
        z[:, a], z[:, b] = c * z[:, a] + s * z[:, b], -s * z[:, a] + c * z[:, b]
        turn = np.tile(np.eye(len(indices)), (len(rows), 1, 1))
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

    def _plausible(self, rows, indices, z, times):
        """Which absolute poses are within reach of their tag's prediction; a tag whose poses were
        rejected RESTART_AFTER times in a row starts again at this one."""
        if X not in indices or Y not in indices:
            return np.ones(len(rows), bool)
        x = self.bank.x[rows]
        distance = np.hypot(z[:, indices.index(X)] - x[:, X], z[:, indices.index(Y)] - x[:, Y])
        reach = self.jump_distance + self.max_speed * np.maximum(times - self.last_pose_time[rows], 0.0)
        keep = distance <= reach
        self.rejected += int(np.sum(~keep))
        self.rejected_in_a_row[rows] = np.where(keep, 0, self.rejected_in_a_row[rows] + 1)
        restart = ~keep & (self.rejected_in_a_row[rows] >= RESTART_AFTER)
        if np.any(restart):
            rows_restart = rows[restart]
            self.bank.initialise(rows_restart, z[restart][:, [indices.index(i) for i in POSE]],
                                 np.tile(np.eye(3) * 1e-6, (len(rows_restart), 1, 1)))
            self.rejected_in_a_row[rows_restart] = 0
            self.last_pose_time[rows_restart] = times[restart]
        return keep

    def _start_tags(self, due):
        """Initialises tags at their first due absolute measurement (earlier differential ones are
        dropped: they carry no position)."""
        for row, entries in enumerate(due):
            if self.initialised[row] or not entries:
                continue
            for k, entry in enumerate(entries):
                if entry.absolute and entry.indices == POSE:
                    self.bank.initialise([row], [entry.z], [entry.R])
                    self.initialised[row] = True
                    self.filter_time[row] = entry.time
                    self.last_measurement[row] = entry.time
                    self.last_pose_time[row] = entry.time
                    due[row] = entries[k + 1:]
                    break
            else:
                due[row] = []
