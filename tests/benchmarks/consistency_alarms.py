#!/usr/bin/env python3
"""The consistency monitor over long runs of the simulated arena (20 robots, the deployed camera chain,
built-in fusion, simulated time), with the cameras calibrated by the transformer calibration as a
user does it:

- quiet: no camera moves for --seconds (default 600): every camera's level over the whole run (the
  goal: no alarm at all), its largest disagreement with the others and its estimated offset;
- drift: camera --camera slides along x at --rate mm a minute from 30 s on: when its WARN comes and
  how far it had drifted then (the goal at 1 mm a minute: before 3 mm).

    tools/ws-env python3 tests/benchmarks/consistency_alarms.py quiet|drift [--seconds S] [--rate MM]
        [--camera I] [--real-time-factor F]
"""
import argparse
import math
import os
import sys

WORKSPACE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(WORKSPACE, 'tests'))
from ros_helpers import calibrated_sim_session  # noqa: E402

ROBOTS = 20
DRIFT_AT = 30.0          # s: the drift starts once every camera has been compared for a while


def consistency_reports(msg):
    """[(stamp, camera, level, {key: value})] of the consistency monitor's statuses in a DiagnosticArray."""
    return [(msg.header.stamp.to_sec(), s.hardware_id, s.level, {kv.key: kv.value for kv in s.values})
            for s in msg.status if s.name.split(':')[0].strip('/') == 'consistency']


def run(scenario, seconds, rate_mm, camera, factor):
    from diagnostic_msgs.msg import DiagnosticArray
    with calibrated_sim_session('consistency_alarms') as (rospy, launches, home, calibration):
        from tycho_common.probe import SimClock, TopicRecorder
        reports = TopicRecorder(rospy, {'/diagnostics': DiagnosticArray}, keep=consistency_reports)
        clock = SimClock(rospy)
        bumps = '[]'
        if scenario == 'drift':
            ramp = seconds - DRIFT_AT
            bumps = '[[%d,%g,%g,0,0,0,0,0,%g]]' % (camera, DRIFT_AT, rate_mm * 1e-3 / 60.0 * ramp, ramp)
        launches.start('tycho_launchers', 'multi_camera.launch', camera='sim', fusion='builtin', robot_count=ROBOTS,
                       last_tag=ROBOTS - 1, calibration_dir=calibration, use_sim_time='true',
                       real_time_factor=factor, camera_bumps=bumps)
        clock.wait_until(seconds, timeout=seconds / factor * 4 + 120)
        clock.stop()
        return [row for rows in reports.stop()['/diagnostics'] for row in rows]


def summary(rows):
    """{camera: (levels seen {level: count}, largest disagreement mm, largest estimated offset mm)}."""
    from tycho_common.health import LARGEST, OFFSET
    out = {}
    for _, name, level, values in rows:
        levels, largest, offset = out.get(name, ({}, 0.0, 0.0))
        levels[level] = levels.get(level, 0) + 1
        if LARGEST in values:
            largest = max(largest, float(values[LARGEST]))
        if OFFSET in values:
            offset = max(offset, math.hypot(*(float(v) for v in values[OFFSET].split(','))))
        out[name] = (levels, largest, offset)
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('scenario', choices=('quiet', 'drift'))
    parser.add_argument('--seconds', type=float, default=None, help='simulated s (quiet: 600; drift: 30 + 180)')
    parser.add_argument('--rate', type=float, default=1.0, help='drift: mm a minute')
    parser.add_argument('--camera', type=int, default=1, help='drift: the camera that slides')
    parser.add_argument('--real-time-factor', type=float, default=0.5)
    args = parser.parse_args()
    seconds = args.seconds or (600.0 if args.scenario == 'quiet' else DRIFT_AT + 180.0)
    rows = run(args.scenario, seconds, args.rate, args.camera, args.real_time_factor)
    names = ('OK', 'WARN', 'ERROR', 'STALE')
    first = min((row[0] for row in rows), default=0.0)
    print('%s, %.0f simulated s, %d consistency reports from %.1f s on:' % (args.scenario, seconds, len(rows), first))
    for name, (levels, largest, offset) in sorted(summary(rows).items()):
        print('  %-9s %s; largest disagreement %.2f mm, largest estimated offset %.2f mm'
              % (name, ', '.join('%s %d' % (names[level], n) for level, n in sorted(levels.items())), largest, offset))
    if args.scenario == 'drift':
        drifting = 'camera_%d' % args.camera
        warned = [t for t, name, level, _ in rows if name == drifting and level >= 1 and t >= DRIFT_AT]
        early = [t for t, name, level, _ in rows if name == drifting and level >= 1 and t < DRIFT_AT]
        if warned:
            print('  %s drifting %.1f mm a minute from %.0f s: WARN at %.1f s, %.2f mm into the drift%s'
                  % (drifting, args.rate, DRIFT_AT, warned[0], (warned[0] - DRIFT_AT) / 60.0 * args.rate,
                     '; WARN before the drift at %.1f s' % early[0] if early else ''))
        else:
            print('  %s drifting %.1f mm a minute from %.0f s: no WARN (drifted %.2f mm)'
                  % (drifting, args.rate, DRIFT_AT, (seconds - DRIFT_AT) / 60.0 * args.rate))


if __name__ == '__main__':
    main()
