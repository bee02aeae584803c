"""The built-in fusion's maths and timing: robot_localization's behaviour on known inputs where we
follow it, and our documented departures where we do not (docs/fusion.md)."""
import math

import numpy as np
import pytest

from tycho_fusion.config import FusionConfigError, camera_inputs, frames_topic, fusion_config, view_topic
from tycho_fusion.engine import FusionEngine
from tycho_fusion.filter import VX, VY, VYAW, X, Y, YAW

TICK = 1.0 / 30
UKF_TYCHO = {
    'frequency': 30, 'two_d_mode': True, 'odom_frame': 'odom', 'world_frame': 'odom', 'publish_tf': True,
    'base_link_frame': 'base_link',
    'odom0': 'camera_0/odom', 'odom0_config': [True, True] + [False] * 3 + [True] + [False] * 9,
    'odom0_differential': True,
    'odom1': 'camera_1/odom', 'odom1_config': [True, True] + [False] * 3 + [True] + [False] * 9,
    'odom1_differential': True,
    'odom2': 'camera_2/odom', 'odom2_config': [True, True] + [False] * 3 + [True] + [False] * 9,
    'odom2_differential': False,
    'process_noise_covariance': list(np.diag([0.05, 0.05, 0.06, 0.03, 0.03, 0.06, 0.025, 0.025, 0.04, 0.01,
                                              0.01, 0.02, 0.01, 0.01, 0.015]).reshape(-1)),
    'initial_estimate_covariance': list((np.eye(15) * 1e-9).reshape(-1)),
}
CAM0, CAM1, CAM2 = 0, 1, 2


def engine(**changes):
    # These known inputs move at 0.5 m/s: above the default max_speed, an e-puck's 0.2.
    return FusionEngine(fusion_config(dict(UKF_TYCHO, **changes)), [7], max_speed=0.5)


def cov(variance):
    return np.eye(3) * variance


def run(eng, seconds, inputs, start=1.0, latency=0.005):
    """Ticks every 1/30 s; inputs(t) → [(sensor, x, y, yaw, variance)] measured at t, stamped t and
    delivered `latency` later. Returns [(tick time, [Estimate])]."""
    out, pending = [], []
    for k in range(int(round(seconds / TICK))):
        now = start + k * TICK
        stamp = now - latency
        for sensor, x, y, yaw, variance in inputs(stamp, k):
            pending.append((stamp + latency, sensor, stamp, x, y, yaw, variance))
        for item in [p for p in pending if p[0] <= now + 1e-12]:
            pending.remove(item)
            _, sensor, stamp_, x, y, yaw, variance = item
            eng.add(sensor, 7, stamp_, 'odom', x, y, yaw, cov(variance))
        out.append((now, eng.tick(now)))
    return out


def estimates(result):
    return [e for _, es in result for e in es]


def started(eng, t=1.0, x=1.0, y=2.0, yaw=0.0):
    """Starts tag 7 with poses of two images (the second confirms it); returns the first output."""
    eng.add(CAM2, 7, t - TICK, 'odom', x, y, yaw, cov(1e-6))
    eng.add(CAM2, 7, t, 'odom', x, y, yaw, cov(1e-6))
    (e,) = eng.tick(t)
    return e


def test_T1a_first_message_starts_the_tag_exactly_a_later_image_confirms_it():
    eng = engine()
    eng.add(CAM2, 7, 0.995, 'odom', 1.0, 2.0, 0.5, cov(1e-6))
    # Departure: the track is tentative (not published) until a pose of a later image confirms it.
    assert eng.tick(1.0) == []
    assert eng.tracks.initialised[0] and not eng.tracks.confirmed[0]
    x, P = eng.bank.x[0], eng.bank.P[0]
    assert np.allclose(x[[X, Y, YAW]], [1, 2, 0.5], atol=1e-12)
    assert np.allclose(x[[VX, VY, VYAW]], 0)
    assert np.allclose(np.diag(P)[[X, Y, YAW]], 1e-6)
    assert np.allclose(np.diag(P)[[VX, VY, VYAW]], 1e-9)
    eng.add(CAM2, 7, 0.995 + 1 / 15.0, 'odom', 1.0, 2.0, 0.5, cov(1e-6))
    (e,) = eng.tick(1.0 + 1 / 15.0)
    assert e.stamp == 0.995 + 1 / 15.0
    assert np.allclose(e.state[[X, Y, YAW]], [1, 2, 0.5], atol=1e-12)


def test_departure_an_unconfirmed_track_is_dropped_and_a_silent_one_forgotten():
    eng = engine()
    eng.add(CAM2, 7, 1.0, 'odom', 1.0, 2.0, 0.5, cov(1e-6))        # a single misread or injected pose
    assert eng.tick(1.0) == []
    eng.add(CAM2, 7, 1.1, 'odom', 2.0, 2.0, 0.5, cov(1e-6))        # out of reach: does not confirm it
    for now in np.arange(1.1, 1.0 + eng.confirm_timeout + 0.1, TICK):
        assert eng.tick(now) == []
    assert not eng.tracks.initialised[0]
    # A confirmed track is published held once stale, then no longer once forgotten.
    started(eng, t=3.0)
    outputs = [(now, eng.tick(now)) for now in np.arange(3.0 + TICK, 3.0 + eng.forget_timeout + 1.0, TICK)]
    held = [now for now, es in outputs if es]
    assert held and all(e.stale for now, es in outputs if now > 3.0 + eng.stale_timeout + 0.1 for e in es)
    assert 3.0 + eng.forget_timeout - 0.1 < max(held) <= 3.0 + eng.forget_timeout + TICK


def test_departure_unserved_tags_are_refused():
    eng = FusionEngine(fusion_config(UKF_TYCHO), [3, 7])
    for tag in (5, 8, -1, 2 ** 40):
        assert 'not served by this fusion' in eng.add(CAM2, tag, 1.0, 'odom', 1.0, 2.0, 0.5, cov(1e-6))
    assert not eng.tracks.initialised.any() and len(eng._queued) == 0


def test_departure_bad_covariances_and_poses_are_refused():
    eng = engine()
    bad = {'covariance not finite': cov(np.nan), 'negative': -cov(1e-6),
           'asymmetric': np.array([[1e-6, 1e-7, 0], [0, 1e-6, 0], [0, 0, 1e-6]]),
           'indefinite': np.array([[1e-6, 2e-6, 0], [2e-6, 1e-6, 0], [0, 0, 1e-6]])}
    for name, covariance in bad.items():
        assert 'positive semi-definite' in eng.add(CAM2, 7, 1.0, 'odom', 1.0, 2.0, 0.5, covariance), name
    assert 'not finite' in eng.add(CAM2, 7, 1.0, 'odom', np.nan, 2.0, 0.5, cov(1e-6))
    assert 'not finite' in eng.add(CAM2, 7, 1.0, 'odom', 1.0, np.inf, 0.5, cov(1e-6))
    assert "frame 'map'" in eng.add(CAM0, 7, 1.0, 'map', 1.0, 2.0, 0.5, cov(1e-6))
    assert len(eng._queued) == 0
    # None of them moved the per-topic stamp gate: a good pose of the same stamp is taken.
    assert eng.add(CAM2, 7, 1.0, 'odom', 1.0, 2.0, 0.5, np.zeros((3, 3))) is None


def test_departure_random_poses_never_restart_a_tag_agreeing_ones_do():
    eng = engine()
    started(eng)
    rng = np.random.default_rng(3)
    t = 1.0
    for k in range(200):               # injected poses all over the arena, between the robot's own
        t += 0.005
        eng.add(CAM2, 7, t, 'odom', *rng.uniform(-1.5, 1.5, 2), 0.0, cov(1e-6))
        eng.tick(t)
    assert np.allclose(eng.bank.x[0][[X, Y]], [1.0, 2.0], atol=1e-6)
    for k in range(8):                 # the robot was moved by hand: eight agreeing poses restart it
        t += 1 / 15.0
        eng.add(CAM2, 7, t, 'odom', -1.0, 0.5, 0.0, cov(1e-6))
        eng.tick(t)
    assert np.allclose(eng.bank.x[0][[X, Y]], [-1.0, 0.5], atol=1e-6)


def test_T1b_static_pose_one_output_per_tick_covariance_reflects_the_measurement():
    result = run(engine(), 10.0, lambda t, k: [(CAM2, 1.0, 2.0, 0.5, 1e-6)])
    assert result[0][1] == [] and all(len(es) == 1 for _, es in result[1:])   # the first is tentative
    for e in estimates(result):
        assert np.allclose(e.state[[X, Y, YAW]], [1, 2, 0.5], atol=1e-9)
    last = estimates(result)[-1]
    # robot_localization publishes ≈ Q·Δt = 1.67e-3 here (its covariance after a correction); a Kalman
    # filter gives ≈ R.
    assert 0.9e-6 < last.covariance[X, X] < 1.1e-6
    assert last.covariance[VX, VX] > 0.01      # unobserved, growing


def test_T1c_large_measurement_variance():
    last = estimates(run(engine(), 10.0, lambda t, k: [(CAM2, 1.0, 2.0, 0.5, 1e-2)]))[-1]
    assert 2.6e-3 < last.covariance[X, X] < 4.0e-3     # the textbook value, ≈ 3.3e-3


def step_inputs(size):
    def inputs(t, k):
        x = 1.0 + size if k >= 90 else 1.0
        return [(CAM0, 1.0, 2.0, 0.5, 1e-3), (CAM1, 5.0, -1.0, 0.5, 1e-3), (CAM2, x, 2.0, 0.5, 1e-6)]
    return inputs


def after_step(result):
    return [es[0] for now, es in result if es and es[0].stamp > 1.0 + 90 * TICK - 0.006]


def test_T2_step_in_the_absolute_pose():
    after = after_step(run(engine(), 5.0, step_inputs(0.03)))
    assert after[0].state[X] >= 1.0 + 0.03 * 0.9994
    assert all(abs(e.state[X] - 1.03) < 1e-5 for e in after[1:])
    assert max(abs(e.state[VX]) + abs(e.state[VY]) for e in after) < 2e-3


def test_T2_departure_an_impossible_jump_is_rejected_then_restarts_the_tag():
    # robot_localization follows a 1 m jump at once; a robot cannot move 1 m in 1/30 s, so the first
    # poses are taken for a misread tag. The tag starts again at the new place after 8 of them when a
    # second camera sees it there too (a robot moved by hand)...
    def moved(t, k):
        x = 2.0 if k >= 90 else 1.0
        return [(CAM0, x, 2.0, 0.5, 1e-3), (CAM2, x, 2.0, 0.5, 1e-6)]
    eng = engine()
    after = after_step(run(eng, 5.0, moved))
    assert all(abs(e.state[X] - 1.0) < 1e-3 for e in after[:7])
    assert all(abs(e.state[X] - 2.0) < 1e-5 for e in after[9:])
    assert eng.rejected >= 8


def test_departure_one_camera_alone_cannot_move_a_tag_another_camera_sees():
    # Camera 2 (absolute) says 1 m away while camera 0 (differential) still sees the tag in place: a
    # misread, or a stray publisher on camera 2's topic. Never followed.
    eng = engine()
    after = after_step(run(eng, 5.0, step_inputs(1.0)))
    assert after[-1].stamp > 5.9 and all(abs(e.state[X] - 1.0) < 1e-3 for e in after)
    # With no other camera seeing the tag, the one that does is followed after stale_timeout.
    def alone(t, k):
        return [(CAM2, 2.0 if k >= 90 else 1.0, 2.0, 0.5, 1e-6)]
    eng = engine()
    after = after_step(run(eng, 5.0, alone))
    moved = [e.stamp for e in after if abs(e.state[X] - 2.0) < 1e-5]
    step = 1.0 + 90 * TICK
    assert moved and step + eng.stale_timeout - 2 * TICK <= min(moved) <= step + eng.stale_timeout + 0.1
    assert all(abs(e.state[X] - 1.0) < 1e-3 for e in after if e.stamp < min(moved))


def motion(v=0.5, w=0.2):
    def pose(t):
        t = t - 1.0
        yaw = w * t
        return v / w * math.sin(yaw), v / w * (1 - math.cos(yaw)), yaw
    return pose


def test_T3_constant_motion_is_tracked():
    truth = motion()

    def inputs(t, k):
        x, y, yaw = truth(t)
        return [(CAM0, x, y, yaw, 1e-3), (CAM1, x + 3.0, y - 1.0, yaw, 1e-3), (CAM2, x, y, yaw, 1e-2)]
    result = estimates(run(engine(), 3.0, inputs))
    later = [e for e in result if e.stamp > 2.0]
    for e in later:
        x, y, yaw = truth(e.stamp)
        assert abs(e.state[X] - x) < 1e-3 and abs(e.state[Y] - y) < 1e-3
        assert abs(math.remainder(e.state[YAW] - yaw, 2 * math.pi)) < 1e-3
        assert abs(e.state[VX] - 0.5) < 1e-3 and abs(e.state[VYAW] - 0.2) < 1e-3
    # robot_localization has vy ≈ +v·ω·Δt/2 (the chord of each step); here the displacement is
    # taken half-way through the turn.
    assert abs(later[-1].state[VY]) < 2e-4


def test_T4_losing_the_absolute_input_never_flips_or_diverges():
    def inputs(t, k):
        x = 0.5 * (t - 1.0)
        sensors = [(CAM0, x, 0.0, 0.0, 1e-3), (CAM1, x, 0.0, 0.0, 1e-3)]
        return sensors + ([(CAM2, x, 0.0, 0.0, 1e-6)] if t < 6.0 else [])
    result = estimates(run(engine(), 65.0, inputs))
    for e in result:
        assert np.all(np.isfinite(e.state)) and np.all(np.isfinite(e.covariance))
        assert abs(e.state[YAW]) < 0.05
        assert np.all(np.linalg.eigvalsh(e.covariance) > 0)
        # robot_localization falls behind (x ≈ 4.80 at 10 s, then diverges); dead reckoning holds.
        assert abs(e.state[X] - 0.5 * (e.stamp - 1.0)) < 0.05
    assert result[-1].covariance[YAW, YAW] > 2.0     # its yaw variance did grow past the flip point


def test_T5a_b_stamps_zero_and_older_are_ignored():
    eng = engine()
    assert 'stamp 0' in eng.add(CAM2, 7, 0.0, 'odom', 1, 2, 0, cov(1e-6))
    assert eng.tick(1.0) == []
    assert eng.add(CAM2, 7, 1.0, 'odom', 1, 2, 0, cov(1e-6)) is None
    assert 'older' in eng.add(CAM2, 7, 0.9, 'odom', 5, 5, 0, cov(1e-6))
    assert eng.add(CAM2, 7, 1.0, 'odom', 1.001, 2, 0, cov(1e-6)) is None     # equal stamp accepted
    assert eng.tick(1.01) == []                     # tentative: no later image yet
    assert eng.add(CAM2, 7, 1.02, 'odom', 1.0005, 2, 0, cov(1e-6)) is None
    (e,) = eng.tick(1.03)
    assert e.state[X] == pytest.approx(1.0005, abs=1e-4)
    assert 'frame' in eng.add(CAM2, 7, 1.1, '/odom', 1, 2, 0, cov(1e-6))


def test_T5c_departure_without_inputs_nothing_is_predicted_then_the_tag_is_held():
    eng = engine()
    result = run(eng, 4.0, lambda t, k: [(CAM2, 0.5 * (t - 1.0), 0.0, 0.0, 1e-6)] if k < 30 else [])
    last_image = 1.0 + 29 * TICK - 0.005
    outputs = [e for _, es in result for e in es if e.stamp > last_image]
    # No prediction past the last image (a robot may have stopped dead there) …
    assert not [e for e in outputs if not e.stale]
    # … then, once no image came for stale_timeout, the tag is held in place at every tick.
    held = [e for e in outputs if e.stale]
    assert held and held[0].stamp >= last_image + eng.stale_timeout
    assert len(held) >= int((4.0 - 1.0 - eng.stale_timeout - 1.0) / TICK) - 1
    assert max(e.state[X] for e in held) - min(e.state[X] for e in held) < 1e-12


def test_T5d_departure_lagged_input_is_fused_at_its_time():
    # robot_localization: output on about half the ticks, trailing the truth by the 80 ms latency.
    # Here: one output per image (every other tick), stamped with the image's time, at the true positions.
    result = run(engine(), 10.0, lambda t, k: [(CAM2, 0.1 * t, 0.0, 0.0, 1e-6)] if k % 2 == 0 else [],
                 latency=0.080)
    ticks = [(now, es) for now, es in result if now > 3.0]
    assert 0.45 * len(ticks) <= sum(1 for _, es in ticks if es) <= 0.55 * len(ticks)
    assert all(0.06 < now - es[0].stamp < 0.13 for now, es in ticks if es)
    assert max(abs(es[0].state[X] - 0.1 * es[0].stamp) for now, es in ticks if es) < 2e-3   # trailing: 8 mm


def test_departure_images_that_arrive_within_one_tick_each_get_their_output():
    # A busy machine delivers several images of a tag between two ticks: each image time is published,
    # with the state it would have had had every image come in its own tick.
    one_tick, own_ticks = engine(), engine()
    started(one_tick)
    started(own_ticks)
    images = [(1.0 + k / 15.0, 1.0 + 0.005 * k) for k in (1, 2, 3)]
    for stamp, x in images:
        one_tick.add(CAM2, 7, stamp, 'odom', x, 2, 0, cov(1e-6))
        one_tick.add(CAM0, 7, stamp, 'odom', x, 2, 0, cov(1e-6))
    together = one_tick.tick(1.25)
    apart = []
    for stamp, x in images:
        own_ticks.add(CAM2, 7, stamp, 'odom', x, 2, 0, cov(1e-6))
        own_ticks.add(CAM0, 7, stamp, 'odom', x, 2, 0, cov(1e-6))
        apart += own_ticks.tick(stamp)
    assert [e.stamp for e in together] == [stamp for stamp, _ in images] == [e.stamp for e in apart]
    for a, b in zip(together, apart):
        assert np.allclose(a.state, b.state) and np.allclose(a.covariance, b.covariance)
    assert one_tick.tick(1.3) == []


def test_T5e_future_message_waits_for_its_time():
    eng = engine()
    started(eng, x=1, y=2, yaw=0)
    eng.add(CAM2, 7, 1.5, 'odom', 1.1, 2, 0, cov(1e-6))
    assert eng.tick(1.2) == []                      # nothing new: the message still waits
    (e,) = eng.tick(1.5)
    assert e.stamp == 1.5 and e.state[X] == pytest.approx(1.1, abs=1e-5)


def test_T6_departure_a_tag_starts_only_with_an_absolute_measurement():
    result = run(engine(), 2.0, lambda t, k: [(CAM0, 0.3 * t, 0.0, 0.0, 1e-3)])
    assert estimates(result) == []


def test_stale_tag_stops_drifting_and_keeps_publishing():
    eng = engine()
    result = run(eng, 5.0, lambda t, k: [(CAM2, 0.1 * (t - 1.0), 0.0, 0.0, 1e-6)] if k < 30 else [])
    late = [es[0] for now, es in result if es and now > 1.0 + 1.0 + eng.stale_timeout + 0.1]
    assert late and all(e.stale for e in late)
    assert max(e.state[X] for e in late) - min(e.state[X] for e in late) < 1e-12
    assert late[-1].covariance[X, X] > late[0].covariance[X, X]
    assert all(e.state[VX] == 0 for e in late)


def test_configuration_checks_and_topics():
    with pytest.raises(FusionConfigError, match='two_d_mode'):
        fusion_config(dict(UKF_TYCHO, two_d_mode=False))
    with pytest.raises(FusionConfigError, match='vx'):
        fusion_config(dict(UKF_TYCHO, odom2_config=[True] * 15))
    config = fusion_config(UKF_TYCHO)
    assert [s.differential for s in config.sensors] == [True, True, False]
    assert config.frequency == pytest.approx(30.0)
    assert frames_topic('camera_2/odom') == '/camera_2/tag_poses' and view_topic('/camera_2/odom') == '/camera_2/view'
    assert frames_topic('odom') == '/tag_poses'


def test_one_input_per_camera_of_an_arena_description():
    five = camera_inputs(dict(UKF_TYCHO, odom1_queue_size=3), ['centre', 'north', 'east', 'south', 'west'])
    assert [five['odom%d' % k] for k in range(5)] == ['%s/odom' % n for n in ('centre', 'north', 'east', 'south', 'west')]
    # The configuration's own settings for the cameras it has, odom0's for the others.
    assert [five['odom%d_differential' % k] for k in range(5)] == [True, True, False, True, True]
    assert 'odom1_queue_size' in five and not any('odom%d_queue_size' % k in five for k in (0, 2, 3, 4))
    assert {k: v for k, v in five.items() if not k[4:5].isdigit()} == \
        {k: v for k, v in UKF_TYCHO.items() if not k[4:5].isdigit()}
    assert [s.topic for s in fusion_config(five).sensors] == ['%s/odom' % n for n in ('centre', 'north', 'east', 'south', 'west')]
    one = camera_inputs(UKF_TYCHO, ['webcam'], '/%s/epuck_3/odom')
    assert sorted(k for k in one if k[4:5].isdigit()) == ['odom0', 'odom0_config', 'odom0_differential']
    assert one['odom0'] == '/webcam/epuck_3/odom'
    with pytest.raises(FusionConfigError, match='no odom0'):
        camera_inputs({k: v for k, v in UKF_TYCHO.items() if not k.startswith('odom0')}, ['a'])
    assert camera_inputs(UKF_TYCHO, ['camera_0', 'camera_1', 'camera_2']) == UKF_TYCHO


def test_output_bytes_decode_as_genpy_messages():
    import rospy
    from nav_msgs.msg import Odometry
    from tf2_msgs.msg import TFMessage
    from tycho_fusion.output import odometry_bodies, split_stamps
    from tycho_fusion.serialise import odometry_bytes_batch, transforms_bytes
    assert split_stamps([12.000000345, 1797000000.9999999999]) == [(12, 345), (1797000001, 0)]
    ((secs, nsecs),) = split_stamps([1797000000 + 123456789e-9])   # as close as a float of epoch seconds allows
    assert secs == 1797000000 and abs(nsecs - 123456789) < 250

    rng = np.random.default_rng(5)
    states = rng.normal(size=(2, 8))
    A = rng.normal(size=(2, 8, 8))
    P = A @ A.transpose(0, 2, 1)
    encoded = odometry_bytes_batch([(1, 2, 'odom', 'base_link_%d' % k) for k in range(2)], odometry_bodies(states, P))
    for k in range(2):
        decoded = Odometry().deserialize(encoded[k])
        s = states[k]
        assert decoded.child_frame_id == 'base_link_%d' % k and decoded.header.stamp == rospy.Time(1, 2)
        assert (decoded.pose.pose.position.x, decoded.pose.pose.position.y) == (s[X], s[Y])
        assert decoded.pose.pose.orientation.z == pytest.approx(math.sin(s[YAW] / 2))
        pose_cov = np.array(decoded.pose.covariance).reshape(6, 6)
        assert np.allclose(pose_cov[np.ix_((0, 1, 5), (0, 1, 5))], P[k][np.ix_((X, Y, YAW), (X, Y, YAW))])
        assert np.allclose(np.diag(pose_cov)[[2, 3, 4]], 1e-6)
        twist_cov = np.array(decoded.twist.covariance).reshape(6, 6)
        assert np.allclose(twist_cov[np.ix_((0, 1, 5), (0, 1, 5))], P[k][np.ix_((VX, VY, VYAW), (VX, VY, VYAW))])
        assert (decoded.twist.twist.linear.x, decoded.twist.twist.angular.z) == (s[VX], s[VYAW])
    tf = TFMessage().deserialize(transforms_bytes([(1, 2, 'odom', 'base_link_0', 0.5, 0.25, -1.0)]))
    assert tf.transforms[0].child_frame_id == 'base_link_0' and tf.transforms[0].transform.translation.y == 0.25


def test_tags_are_independent_whatever_their_cameras_send_together():
    """Tags fused in one engine (one batch a tick, mixed cameras in each round) give what each gives
    alone: here camera 0 drops images of tag 2, camera 2 those of tag 3, and messages come batched."""
    config = fusion_config(UKF_TYCHO)
    together = FusionEngine(config, [1, 2, 3])
    alone = {tag: FusionEngine(config, [tag]) for tag in (1, 2, 3)}
    rng = np.random.default_rng(4)

    def pose(tag, t):
        return (0.1 * tag + 0.12 * math.cos(t + tag), 0.12 * math.sin(t + tag), t + tag + math.pi / 2)
    for frame in range(60):
        stamp = 1.0 + frame / 15.0
        batch = []
        for tag in (1, 2, 3):
            for sensor in (CAM0, CAM1, CAM2):
                if (tag, sensor) == (2, CAM0) and frame % 3 == 1 or (tag, sensor) == (3, CAM2) and frame % 4 == 2:
                    continue
                x, y, yaw = np.add(pose(tag, stamp), rng.normal(0, 1e-4, 3))
                batch.append((sensor, tag, stamp, x, y, yaw))
        rng.shuffle(batch)
        together.add_batch(*zip(*[b[:3] for b in batch]), ['odom'] * len(batch), *zip(*[b[3:] for b in batch]),
                           [cov(1e-6)] * len(batch))
        for sensor, tag, stamp_, x, y, yaw in batch:
            alone[tag].add(sensor, tag, stamp_, 'odom', x, y, yaw, cov(1e-6))
        for now in (stamp + 0.02, stamp + 0.02 + TICK):
            merged = {e.tag_id: e for e in together.tick(now)}
            for tag, eng in alone.items():
                single = eng.tick(now)
                assert [e.stamp for e in single] == ([merged[tag].stamp] if tag in merged else [])
                if single:
                    assert np.allclose(single[0].state, merged[tag].state, atol=1e-12)
                    assert np.allclose(single[0].covariance, merged[tag].covariance, atol=1e-15)


def test_a_dropped_track_is_exactly_a_tag_never_seen():
    from tycho_fusion.engine import Tracks
    tracks, fresh = Tracks(3, 2), Tracks(3, 2)
    for name, _, _ in tracks.fields:
        getattr(tracks, name)[...] = 1
    tracks.reset([1])
    for name, _, _ in tracks.fields:
        assert np.array_equal(getattr(tracks, name)[1], getattr(fresh, name)[1], equal_nan=True), name
        assert (getattr(tracks, name)[[0, 2]] == 1).all(), name
