"""What is in the simulated arena and how it moves: e-pucks, the calibration board, the dictionary sheet.

Everything tagged is a rigid `Body` on the plane at tag height. A body is drawn as `layers` (a plate or
an e-puck shell, then its tags) in its own frame; its pose is in the world frame (floor, origin at the
centre of the tracking area). The arena frame, in which ground truth is reported, is the frame the
transformer calibration board defines; `arena_origin` is the board's pose in the world.
"""
import collections
import math

import numpy as np

from tycho_common.board import BOARD_HEIGHT, CALIBRATION_TAG_IDS, MARKER_SIZE, board_tag_positions, marker_corners_local

TAG_HEIGHT = BOARD_HEIGHT  # m, tag above the floor (e-puck with omni-vision module), as the board's
TAG_SIZE = 0.05            # m, marker plus 0.5 cm white margin
EPUCK_RADIUS = 0.035       # m, 7 cm body
MAX_SPEED = 0.13           # m/s, e-puck top speed
# The arena's own limits (ukf_tycho.yaml acceleration_limits): 1.3 m/s², 3.4 rad/s².
MAX_ACCELERATION = 1.3
MAX_TURN_ACCELERATION = 3.4
ROBOT_CLEARANCE = 0.01     # m kept between two bodies
#: Where the calibration board stands by default (its pose defines the arena frame): placed by hand,
#: 3 cm off centre and turned by 2.9°. A board exactly aligned with camera 2's pixel grid would round
#: all its corners alike and calibrate worse than a real one.
DEFAULT_BOARD_POSE = (0.03, -0.02, 0.05)
SCENARIOS = ('robots', 'static', 'calibration_board', 'dictionary', 'checkerboard')

# Corners of a tag in its own frame (tycho_common.board's convention).
MARKER_CORNERS_LOCAL = marker_corners_local(MARKER_SIZE)

def marker_corners_world(x, y, yaw, size=MARKER_SIZE):
    """(4, 3) world coordinates (at tag height) of the corners of a marker of side `size` centred at
    world (x, y) with heading `yaw`."""
    xy = MARKER_CORNERS_LOCAL * (size / MARKER_SIZE) @ rotation(yaw).T + (x, y)
    return np.hstack([xy, np.full((4, 1), TAG_HEIGHT)])


def arena_to_world(x, y, yaw, arena_origin):
    """World pose of the arena-frame pose (x, y, yaw)."""
    ox, oy, oyaw = arena_origin
    wx, wy = rotation(oyaw) @ (x, y)
    return ox + wx, oy + wy, yaw + oyaw


Layer = collections.namedtuple('Layer', 'kind tag_id offset')
Layer.__doc__ = """One drawn part of a body: kind 'tag' | 'epuck' | 'board' | 'sheet', at `offset`
(x, y) in the body frame; tag_id only for tags."""

TagTruth = collections.namedtuple('TagTruth', 'tag_id x y yaw vx vy omega corners')
TagTruth.__doc__ = """Ground truth of one tag: centre (x, y) and yaw in the arena frame; velocity
(vx, vy) in the arena frame and yaw rate; corners: {camera name: (4, 2) true pixel corners} for
the cameras that see all four corners."""


def rotation(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


def wrap_angle(angle):
    """`angle` in [−π, π)."""
    return (angle + math.pi) % (2 * math.pi) - math.pi


class Body(object):
    """A rigid tagged object: pose (x, y, yaw) and velocity in the world frame."""

    def __init__(self, layers, x, y, yaw, radius):
        self.layers = tuple(layers)
        self.x, self.y, self.yaw = float(x), float(y), float(yaw)
        self.vx = self.vy = self.omega = 0.0
        self.radius = radius   # bounding radius of everything drawn, m

    @property
    def tags(self):
        return [layer for layer in self.layers if layer.kind == 'tag']

    def layer_pose(self, layer):
        """(x, y, yaw) of `layer` in the world frame."""
        ox, oy = rotation(self.yaw) @ np.asarray(layer.offset)
        return self.x + ox, self.y + oy, self.yaw


class Scene(object):
    """Bodies, their motion and the arena frame; `step(dt)` advances time."""

    def __init__(self, bodies, motion, area_size, arena_origin=(0.0, 0.0, 0.0)):
        self.bodies = list(bodies)
        self.motion = motion
        self.area_size = tuple(area_size)
        self.arena_origin = tuple(float(v) for v in arena_origin)
        self.time = 0.0

    def step(self, dt):
        self.motion.step(self.bodies, self.time, dt)
        self.time += dt

    def world_to_arena(self, xy):
        """Arena-frame coordinates of world points (…, 2)."""
        ox, oy, oyaw = self.arena_origin
        return (np.asarray(xy, np.float64) - (ox, oy)) @ rotation(oyaw)

    def tag_corners_world(self, body, layer):
        """(4, 3) world coordinates of the marker corners of tag `layer` of `body`."""
        return marker_corners_world(*body.layer_pose(layer))

    def ground_truth(self, cameras):
        """[TagTruth] of every tag, with true pixel corners in each camera that sees it."""
        truths = []
        oyaw = self.arena_origin[2]
        for body in self.bodies:
            for layer in body.tags:
                x, y, yaw = body.layer_pose(layer)
                # Velocity of the tag's centre: body velocity plus rotation about the body centre.
                rx, ry = x - body.x, y - body.y
                v_world = (body.vx - body.omega * ry, body.vy + body.omega * rx)
                ax, ay = self.world_to_arena([x, y])
                vx, vy = rotation(-oyaw) @ v_world
                corners_world = self.tag_corners_world(body, layer)
                corners = {}
                for camera in cameras:
                    pixels = camera.project(corners_world)
                    if camera.sees(pixels):
                        corners[camera.name] = pixels
                truths.append(TagTruth(layer.tag_id, float(ax), float(ay), wrap_angle(yaw - oyaw),
                                       float(vx), float(vy), body.omega, corners))
        return truths


class Static(object):
    """Nothing moves."""

    def step(self, bodies, time, dt):
        for body in bodies:
            body.vx = body.vy = body.omega = 0.0


class RandomWalk(object):
    """Seeded random walk of e-pucks: runs of random speed (≤ MAX_SPEED) and turn rate, reached with
    limited accelerations, and pauses (PAUSE_SHARE of the plans). An e-puck's controller sets its wheel
    speeds directly and its stepper motors follow within milliseconds, so a robot enters a pause by
    stopping dead and leaves it by starting dead at the next run's speed. A robot whose next step would
    leave the area or come too close to another also stops dead and turns on the spot instead."""

    PAUSE_SHARE = 0.2

    def __init__(self, area_size, seed, max_speed=MAX_SPEED):
        self.half = np.asarray(area_size, np.float64) / 2 - EPUCK_RADIUS
        self.rng = np.random.default_rng(seed)
        self.max_speed = max_speed
        self.plans = {}

    def _new_plan(self, blocked, after_pause=False):
        """A plan: speed, turn rate, seconds left, and whether it is reached at once ('dead')."""
        if blocked:
            return {'speed': 0.0, 'turn': self.rng.choice([-2.0, 2.0]), 'left': self.rng.uniform(0.3, 1.0),
                    'dead': True}
        if not after_pause and self.rng.uniform() < self.PAUSE_SHARE:
            return {'speed': 0.0, 'turn': 0.0, 'left': self.rng.uniform(0.5, 2.0), 'dead': True, 'pause': True}
        return {'speed': self.rng.uniform(0.3, 1.0) * self.max_speed,
                'turn': self.rng.uniform(-1.2, 1.2), 'left': self.rng.uniform(0.5, 3.0), 'dead': after_pause}

    def step(self, bodies, time, dt):
        positions = np.array([[b.x, b.y] for b in bodies])
        min_distance = 2 * EPUCK_RADIUS + ROBOT_CLEARANCE
        for index, body in enumerate(bodies):
            plan = self.plans.get(index)
            if plan is None or plan['left'] <= 0:
                plan = self.plans[index] = self._new_plan(False, after_pause=bool(plan and plan.get('pause')))
            plan['left'] -= dt
            if plan['dead']:
                speed, turn = plan['speed'], plan['turn']
            else:
                current = math.hypot(body.vx, body.vy)
                speed = current + float(np.clip(plan['speed'] - current, -MAX_ACCELERATION * dt,
                                                MAX_ACCELERATION * dt))
                turn = body.omega + float(np.clip(plan['turn'] - body.omega, -MAX_TURN_ACCELERATION * dt,
                                                  MAX_TURN_ACCELERATION * dt))
            yaw = body.yaw + turn * dt
            target = positions[index] + speed * dt * np.array([math.cos(yaw), math.sin(yaw)])
            others = np.delete(positions, index, axis=0)
            free = np.all(np.abs(target) <= self.half) and (
                len(others) == 0 or np.min(np.hypot(*(others - target).T)) >= min_distance)
            if not free:
                # Turn on the spot, and keep turning for a while before trying a new run.
                target = positions[index]
                if plan['speed'] > 0:
                    plan = self.plans[index] = self._new_plan(blocked=True)
            body.vx, body.vy = (target - positions[index]) / dt
            body.omega = turn
            body.x, body.y, body.yaw = target[0], target[1], wrap_angle(yaw)
            positions[index] = target


class FollowsPath(object):
    """Moves every body along pose(t) = (x, y, yaw), its velocities those of the step."""

    def step(self, bodies, time, dt):
        for body in bodies:
            x, y, yaw = self.pose(time + dt)
            body.vx, body.vy = (x - body.x) / dt, (y - body.y) / dt
            body.omega = wrap_angle(yaw - body.yaw) / dt
            body.x, body.y, body.yaw = x, y, yaw


class BoardTour(FollowsPath):
    """The calibration board as a person handles it: standing at `origin` (the arena frame) for
    REFERENCE_HOLD s, then laid down for PLACEMENT_HOLD s at each of `placements` (x, y, yaw in the
    world) in turn, carried between them at CARRY_SPEED; back to the origin, and again."""

    REFERENCE_HOLD = 3.0
    PLACEMENT_HOLD = 0.8
    CARRY_SPEED = 1.5

    def __init__(self, origin, placements):
        self.segments = []       # (start, end, pose at start, pose at end)
        t, here = 0.0, tuple(origin)
        for target, hold in [(tuple(origin), self.REFERENCE_HOLD)] + [(tuple(p), self.PLACEMENT_HOLD) for p in placements]:
            carry = math.hypot(target[0] - here[0], target[1] - here[1]) / self.CARRY_SPEED
            if carry > 0:
                self.segments.append((t, t + carry, here, target))
                t += carry
            self.segments.append((t, t + hold, target, target))
            t, here = t + hold, target
        back = math.hypot(origin[0] - here[0], origin[1] - here[1]) / self.CARRY_SPEED
        if back > 0:
            self.segments.append((t, t + back, here, tuple(origin)))
            t += back
        self.period = t

    def pose(self, t):
        t = t % self.period
        for start, end, a, b in self.segments:
            if t < end:
                f = (t - start) / (end - start)
                return (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), a[2] + f * wrap_angle(b[2] - a[2]))
        return self.segments[-1][3]



def tour_placements(cameras, origin, rng, fractions=((0.15, 0.2), (0.5, 0.2), (0.85, 0.2), (0.85, 0.5), (0.85, 0.8),
                                                      (0.5, 0.8), (0.15, 0.8), (0.15, 0.5))):
    """Where the board is laid down in BoardTour: for each camera, near these fractions of its image
    (x, y), turned as by hand, moved towards the image centre until the whole board is in view."""
    placements = []
    positions = board_tag_positions()
    for camera in cameras:
        for fx, fy in fractions:
            yaw = origin[2] + rng.uniform(-0.4, 0.4)
            for shrink in np.linspace(1.0, 0.0, 11):
                u = camera.width * (0.5 + shrink * (fx - 0.5))
                v = camera.height * (0.5 + shrink * (fy - 0.5))
                x, y, _ = camera.unproject([u, v], TAG_HEIGHT)
                corners = [marker_corners_world(*(np.array([x, y]) + rotation(yaw) @ positions[i]), yaw)
                           for i in CALIBRATION_TAG_IDS]
                if camera.sees(camera.project(np.concatenate(corners)), margin=8):
                    placements.append((float(x), float(y), float(yaw)))
                    break
    return placements


class SheetPath(FollowsPath):
    """The printed dictionary moved by hand over the cameras' overlap: a smooth, slow figure with
    a gentle rotation (peak speed about 0.11 m/s)."""

    def __init__(self, centre=(0.0, 0.0)):
        self.centre = centre

    def pose(self, t):
        x = self.centre[0] + 0.10 * math.sin(2 * math.pi * t / 13.0)
        y = self.centre[1] + 0.60 * math.sin(2 * math.pi * t / 40.0)
        yaw = 0.3 * math.sin(2 * math.pi * t / 29.0)
        return x, y, yaw


def _epuck(tag_id, x, y, yaw):
    layers = [Layer('epuck', None, (0.0, 0.0)), Layer('tag', tag_id, (0.0, 0.0))]
    return Body(layers, x, y, yaw, radius=EPUCK_RADIUS)


def place_robots(ids, area_size, rng):
    """e-pucks with `ids` at random non-overlapping poses inside the area."""
    half = np.asarray(area_size, np.float64) / 2 - EPUCK_RADIUS
    min_distance = 2 * EPUCK_RADIUS + ROBOT_CLEARANCE
    placed = []
    for tag_id in ids:
        for _ in range(10000):
            x, y = rng.uniform(-half, half)
            if all(math.hypot(x - b.x, y - b.y) >= min_distance for b in placed):
                placed.append(_epuck(tag_id, x, y, rng.uniform(-math.pi, math.pi)))
                break
        else:
            raise ValueError('cannot place %d robots in a %gx%g m area' % ((len(ids),) + tuple(area_size)))
    return placed


BOARD_SIZE = 0.42          # m, square plate carrying the nine calibration tags
DICTIONARY_COLUMNS = 5
DICTIONARY_PITCH = 0.065   # m between tag centres on the printed sheet
DICTIONARY_SIZE = 50


def dictionary_sheet_size():
    rows = -(-DICTIONARY_SIZE // DICTIONARY_COLUMNS)
    return (DICTIONARY_COLUMNS * DICTIONARY_PITCH + 0.02, rows * DICTIONARY_PITCH + 0.02)


def build_scene(scenario, area_size, robot_ids=(), seed=0, arena_origin=(0.0, 0.0, 0.0), cameras=()):
    """The Scene of `scenario` (one of SCENARIOS but checkerboard, which moves with the cameras:
    tycho_sim.checkerboard); the calibration board's tour covers the views of `cameras`."""
    rng = np.random.default_rng(seed)
    if scenario in ('robots', 'static'):
        bodies = place_robots(robot_ids, area_size, rng)
        motion = RandomWalk(area_size, seed + 1) if scenario == 'robots' else Static()
    elif scenario == 'calibration_board':
        layers = [Layer('board', None, (0.0, 0.0))]
        layers += [Layer('tag', i, board_tag_positions()[i]) for i in CALIBRATION_TAG_IDS]
        bodies = [Body(layers, arena_origin[0], arena_origin[1], arena_origin[2], radius=BOARD_SIZE / math.sqrt(2))]
        motion = BoardTour(arena_origin, tour_placements(cameras, arena_origin, rng))
    elif scenario == 'dictionary':
        width, height = dictionary_sheet_size()
        rows = -(-DICTIONARY_SIZE // DICTIONARY_COLUMNS)
        layers = [Layer('sheet', None, (0.0, 0.0))]
        for tag_id in range(DICTIONARY_SIZE):
            row, col = divmod(tag_id, DICTIONARY_COLUMNS)
            layers.append(Layer('tag', tag_id, ((col - (DICTIONARY_COLUMNS - 1) / 2) * DICTIONARY_PITCH,
                                                ((rows - 1) / 2 - row) * DICTIONARY_PITCH)))
        motion = SheetPath()
        bodies = [Body(layers, *motion.pose(0.0), radius=math.hypot(width, height) / 2)]
    else:
        raise ValueError('unknown scenario %r (one of %s)' % (scenario, ', '.join(SCENARIOS)))
    return Scene(bodies, motion, area_size, arena_origin)
