"""The built-in fusion's bookkeeping, without ROS: measurement gates, differential inputs, time
stepping and which tags publish on a tick — robot_localization's rules for this configuration
(spec robot-localization-ukf.md §2.4, §2.5, §5, §6, §7.2) over a FilterBank of every tag.

Per tag, as robot_localization does per node: measurements wait in a queue until the tick at or after
their stamp; each one predicts the filter from its time T_f to the stamp (none if the stamp is not
later), then corrects; T_f never moves back. A tag publishes when T_f advanced past its last output,
stamped T_f; at most once per tick.

Departures (all documented in the package README):
- when a tag has had no output for sensor_timeout (no camera image arrived in time), the tick
  publishes its state extrapolated to `now`, stamped `now`, without moving the filter there.
  robot_localization moves the filter itself to `now`, and then fuses the images that arrive late
  (camera latency is well over one 30 Hz tick) as if they were taken at `now`: its pose trails the
  truth by the latency. Here a late image is fused at its own time;
- a tag starts at its first absolute measurement (robot_localization would start a tag first seen
  by a differential camera at the origin);
- a tag no camera has seen for `stale_timeout` stops drifting: velocities and accelerations go to
  zero, the pose stays, its covariance keeps growing with Q·Δt, and it is published at every tick,
  stamped with the tick time;
- duplicate stamps on a differential topic (Δt = 0) are skipped instead of fusing infinities.
"""
import collections
import math

import numpy as np

from tycho_fusion.filter import POSE, VELOCITY, YAW, FilterBank

Estimate = collections.namedtuple('Estimate', 'tag_id stamp state covariance stale')
_Entry = collections.namedtuple('_Entry', 'time seq absolute indices z R')


class FusionEngine(object):
    """All tags of one fusion: add() measurements as they arrive, tick() at the output frequency."""

    def __init__(self, config, tag_ids, stale_timeout=1.0):
        self.config = config
        self.tag_ids = list(tag_ids)
        self.row = {tag: i for i, tag in enumerate(self.tag_ids)}
        n = len(self.tag_ids)
        self.bank = FilterBank(n, config.process_noise, config.initial_covariance)
        self.stale_timeout = stale_timeout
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
            # Motion in the previous pose's own frame, per second.
            c, s = math.cos(previous[3]), math.sin(previous[3])
            dx, dy = x - previous[1], y - previous[2]
            velocity = ((c * dx + s * dy) / dt, (-s * dx + c * dy) / dt,
                        math.remainder(yaw - previous[3], 2 * math.pi) / dt)
            # robot_localization's (C_cur + C_prev)·Δt.
            R = [[(covariance[a][b] + previous[4][a][b]) * dt for b in positions] for a in positions]
            self._queue(tag_id, stamp, False, tuple(VELOCITY[k] for k in positions),
                        [velocity[k] for k in positions], R)
        else:
            if frame_id != self.config.world_frame:
                return '%s tag %d: frame %r is not %r; ignored' % (sensor.topic, tag_id, frame_id,
                                                                    self.config.world_frame)
            pose = (x, y, yaw)
            self._queue(tag_id, stamp, True, tuple(POSE[k] for k in positions), [pose[k] for k in positions],
                        [[covariance[a][b] for b in positions] for a in positions])
        return None

    def _queue(self, tag_id, stamp, absolute, indices, z, R):
        self._seq += 1
        self.queues[self.row[tag_id]].append(_Entry(stamp, self._seq, absolute, indices, z, R))

    def tick(self, now):
        """Processes what is due at `now`; returns the Estimates to publish."""
        due = []
        for row, queue in enumerate(self.queues):
            ready = sorted((e for e in queue if e.time <= now), key=lambda e: (e.time, e.seq))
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
                self.bank.correct([row for row, _ in members], indices, [e.z for _, e in members],
                                  [e.R for _, e in members], angles)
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
        # 0.9: a timer tick that comes a little early still counts as a whole tick.
        late = self.initialised & ~advanced & (now - self.last_output >= 0.9 * self.config.sensor_timeout)
        rows = np.flatnonzero(late)
        if len(rows):
            states, covariances = self.bank.predicted(rows, now - self.filter_time[rows])
            self.last_output[rows] = now
            out += [Estimate(self.tag_ids[row], float(now), x, P, bool(self.frozen[row]))
                    for row, x, P in zip(rows, states, covariances)]
        return out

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
                    due[row] = entries[k + 1:]
                    break
            else:
                due[row] = []
