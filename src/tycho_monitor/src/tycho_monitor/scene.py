"""What RViz draws of the arena beyond the original's TF frames: each robot as a disc with its ID and a
short trail, greyed when no camera sees its tag; each camera's view as an outline on the floor."""
import collections
import colorsys
import math

from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

DISC_DIAMETER = 0.07      # m, an e-puck
DISC_HEIGHT = 0.01
STALE = ColorRGBA(0.5, 0.5, 0.5, 0.6)
VIEW_COLOURS = [ColorRGBA(1.0, 0.55, 0.0, 1.0), ColorRGBA(0.2, 0.6, 1.0, 1.0), ColorRGBA(0.3, 1.0, 0.3, 1.0)]

Robot = collections.namedtuple('Robot', 'tag_id x y yaw fresh')


def robot_colour(tag_id):
    """A colour of its own for each ID (hues spread by the golden ratio)."""
    r, g, b = colorsys.hsv_to_rgb((tag_id * 0.618034) % 1.0, 0.85, 1.0)
    return ColorRGBA(r, g, b, 1.0)


def _marker(kind, namespace, marker_id, frame, stamp, lifetime):
    m = Marker(type=kind, ns=namespace, id=marker_id, action=Marker.ADD)
    m.header.frame_id, m.header.stamp = frame, stamp
    m.pose.orientation.w = 1.0
    m.lifetime = lifetime
    return m


def arena_markers(robots, trails, views, frame, stamp, lifetime):
    """MarkerArray of `robots` [Robot], their `trails` {tag id: [(x, y)]} and the cameras' `views`
    [(camera name, [(x, y)])], in `frame`; each marker lives `lifetime` (a rospy Duration), so a robot
    no longer published disappears."""
    out = MarkerArray()
    for robot in robots:
        colour = robot_colour(robot.tag_id) if robot.fresh else STALE
        disc = _marker(Marker.CYLINDER, 'robots', robot.tag_id, frame, stamp, lifetime)
        disc.pose.position.x, disc.pose.position.y, disc.pose.position.z = robot.x, robot.y, DISC_HEIGHT / 2
        disc.pose.orientation.z, disc.pose.orientation.w = math.sin(robot.yaw / 2), math.cos(robot.yaw / 2)
        disc.scale.x = disc.scale.y = DISC_DIAMETER
        disc.scale.z = DISC_HEIGHT
        disc.color = colour
        heading = _marker(Marker.LINE_LIST, 'headings', robot.tag_id, frame, stamp, lifetime)
        heading.scale.x = 0.008
        heading.points = [Point(robot.x, robot.y, DISC_HEIGHT * 1.5),
                          Point(robot.x + DISC_DIAMETER * 0.6 * math.cos(robot.yaw),
                                robot.y + DISC_DIAMETER * 0.6 * math.sin(robot.yaw), DISC_HEIGHT * 1.5)]
        heading.color = ColorRGBA(0.0, 0.0, 0.0, 1.0)
        label = _marker(Marker.TEXT_VIEW_FACING, 'labels', robot.tag_id, frame, stamp, lifetime)
        label.pose.position.x, label.pose.position.y, label.pose.position.z = robot.x, robot.y + 0.06, 0.05
        label.scale.z = 0.05
        label.color = ColorRGBA(1.0, 1.0, 1.0, 1.0) if robot.fresh else STALE
        label.text = str(robot.tag_id) if robot.fresh else '%d (stale)' % robot.tag_id
        out.markers += [disc, heading, label]
        trail = trails.get(robot.tag_id, [])
        if len(trail) >= 2:
            line = _marker(Marker.LINE_STRIP, 'trails', robot.tag_id, frame, stamp, lifetime)
            line.scale.x = 0.006
            line.color = ColorRGBA(colour.r, colour.g, colour.b, 0.6)
            line.points = [Point(x, y, 0.0) for x, y in trail]
            out.markers.append(line)
    for index, (camera, outline) in enumerate(views):
        line = _marker(Marker.LINE_STRIP, 'views', index, frame, stamp, lifetime)
        line.scale.x = 0.01
        line.color = VIEW_COLOURS[index % len(VIEW_COLOURS)]
        line.points = [Point(x, y, 0.0) for x, y in list(outline) + list(outline[:1])]
        name = _marker(Marker.TEXT_VIEW_FACING, 'view_names', index, frame, stamp, lifetime)
        name.pose.position.x, name.pose.position.y = outline[0][0], outline[0][1]
        name.scale.z, name.color, name.text = 0.08, line.color, camera
        out.markers += [line, name]
    return out


class Trails(object):
    """The last `length` positions of each robot."""

    def __init__(self, length):
        self.length = length
        self.points = {}

    def add(self, robots):
        for robot in robots:
            trail = self.points.setdefault(robot.tag_id, collections.deque(maxlen=self.length))
            trail.append((robot.x, robot.y))
        for tag_id in set(self.points) - {r.tag_id for r in robots}:
            del self.points[tag_id]
        return {tag_id: list(points) for tag_id, points in self.points.items()}
