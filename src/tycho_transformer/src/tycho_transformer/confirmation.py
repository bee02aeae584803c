"""Which of a camera's tag poses are plausible enough to publish: misread tag IDs never reach a robot.

A marker the detector finds is not always a tag: a pattern inside another tag can decode as a small
marker of another ID, and a tag's bits can be misread as another tag's ID. Every consumer downstream
(robot_localization, the built-in fusion, a bag) would take such a pose for a robot. So, per camera:

- a detection whose size is far from a tag's (all tags have the same printed size, so the camera's
  calibration gives their size in pixels), or that lies inside another marker, is not a tag
  (`marker_checks`);
- an ID's pose goes out when it continues that camera's last published pose of the ID (within
  `jump_distance` plus what a robot covers at `max_speed` since then) and does not lie where the
  camera saw another tag within the last RECENT s (after a gap the reach has grown: a neighbour's tag
  misread as this ID would continue it);
- otherwise — a new ID, one not published for `lost_after`, or a pose farther than a robot can move —
  it is held back until confirmed: seen in `confirm_count` of the camera's last `confirm_frames` frames
  near the same place, and not where the camera last saw another tag (a misread of that tag). With the
  defaults (2 of 3) a tag entering the view is published from its second frame: one frame of latency.
"""
import collections
import math

import numpy as np

from tycho_common.board import MARKER_SIZE
from tycho_common.checks import Problem
from tycho_common.params import Param, ParameterError, non_negative, positive


CONFIRMATION_PARAMS = (
    Param('marker_size', MARKER_SIZE, float, 'm, side of every tag\'s black-bordered marker', positive),
    Param('size_tolerance', 0.25, float, 'a detection whose side differs from marker_size by more than this '
          'fraction is not a tag', positive),
    Param('confirm_count', 2, int, 'frames (of the last confirm_frames) in which a new or jumping ID must be '
          'seen near the same place before it is published; 1: no confirmation', positive),
    Param('confirm_frames', 3, int, 'frames of this camera over which confirm_count is counted', positive),
    Param('lost_after', 1.0, float, 's after which an ID not published counts as new again', positive),
    Param('jump_distance', 0.02, float, 'm a pose may differ from the last one beyond a robot\'s motion '
          '(measurement noise, motion within the frame)', non_negative),
    Param('max_speed', 0.2, float, 'm/s, fastest a robot moves (e-puck: 0.13)', positive),
)


def marker_checks(ids, corners_arena, marker_size, size_tolerance):
    """(keep (n,) bool, [Problem]) of markers `ids` with arena-frame corners (n, 4, 2): the side of
    each must be within size_tolerance of marker_size, and its centre not inside another, larger
    marker."""
    corners = np.asarray(corners_arena, np.float64).reshape(-1, 4, 2)
    edges = np.roll(corners, -1, axis=1) - corners
    side = np.hypot(edges[..., 0], edges[..., 1]).mean(axis=1)
    sized = np.abs(side - marker_size) <= size_tolerance * marker_size
    problems = [Problem('not a tag\'s size', 'tag %d: a marker %.1f mm wide, not %.0f mm ± %.0f %%: not a tag; '
                        'dropped' % (ids[k], side[k] * 1e3, marker_size * 1e3, size_tolerance * 100))
                for k in np.flatnonzero(~sized)]
    centres = corners.mean(axis=1)
    # Signed distance of every centre to every marker's edges (positive inside, corners turn either way).
    normal = np.stack([-edges[..., 1], edges[..., 0]], axis=-1) / np.maximum(side[:, None, None], 1e-12)
    turning = np.sign(np.sum(corners[..., 0] * np.roll(corners[..., 1], -1, axis=1)
                             - np.roll(corners[..., 0], -1, axis=1) * corners[..., 1], axis=1))
    offset = centres[:, None, None, :] - corners[None]                               # (point, marker, k, 2)
    inside = (np.einsum('pmkj,mkj->pmk', offset, normal) * turning[None, :, None] > 0).all(axis=2)
    np.fill_diagonal(inside, False)
    nested = (inside & (side[None, :] > side[:, None])).any(axis=1)
    problems += [Problem('inside another marker', 'tag %d: a marker inside another marker: not a tag; dropped'
                         % ids[k]) for k in np.flatnonzero(nested & sized)]
    return sized & ~nested, problems


Published = collections.namedtuple('Published', 'x y time')
# s: another tag published this recently where a continuing pose lies makes it a misread of that tag.
# A robot cannot be there itself: in 0.25 s the other moved 3 cm at most, and two tags' centres are
# an e-puck's width (7 cm) apart.
RECENT = 0.25


class IdConfirmation(object):
    """The per-ID memory of one camera; `plausible(frame_poses, time)` says which poses go out."""

    def __init__(self, confirm_count=2, confirm_frames=3, lost_after=1.0, jump_distance=0.02, max_speed=0.2,
                 marker_size=MARKER_SIZE):
        self.confirm_count, self.confirm_frames = confirm_count, confirm_frames
        self.lost_after, self.jump_distance, self.max_speed = lost_after, jump_distance, max_speed
        self.marker_size = marker_size
        self.frame = 0
        self.published = {}                       # tag id → Published
        self.seen = collections.defaultdict(collections.deque)   # tag id → [(frame, time, x, y)] unpublished

    @classmethod
    def from_params(cls, params):
        if params['confirm_count'] > params['confirm_frames']:
            raise ParameterError('parameter confirm_count = %d: must not exceed confirm_frames = %d'
                                 % (params['confirm_count'], params['confirm_frames']))
        return cls(params['confirm_count'], params['confirm_frames'], params['lost_after'], params['jump_distance'],
                   params['max_speed'], params['marker_size'])

    def _continues(self, pose, time):
        last = self.published.get(pose.tag_id)
        if last is None or not 0 <= time - last.time <= self.lost_after:
            return False
        return math.hypot(pose.x - last.x, pose.y - last.y) <= self.jump_distance + self.max_speed * (time - last.time)

    def _where_another_was(self, pose, time, within=None):
        """Whether the camera saw another tag at this place in the last `within` s (default
        lost_after): then this is that tag misread."""
        within = self.lost_after if within is None else within
        return any(tag_id != pose.tag_id and 0 <= time - last.time <= within
                   and math.hypot(pose.x - last.x, pose.y - last.y) < self.marker_size
                   for tag_id, last in self.published.items())

    def _confirmed(self, pose, time):
        seen = self.seen[pose.tag_id]
        seen.append((self.frame, time, pose.x, pose.y))
        while seen[0][0] <= self.frame - self.confirm_frames:
            seen.popleft()
        near = [s for s in seen if math.hypot(s[2] - pose.x, s[3] - pose.y)
                <= self.jump_distance + self.max_speed * abs(time - s[1])]
        return len(near) >= self.confirm_count and not self._where_another_was(pose, time)

    def plausible(self, poses, time):
        """(poses to publish, [Problem] for the IDs whose detections were never confirmed) of one
        frame's TagPoses at `time` (s). A detection held back is not a problem yet: a tag entering the
        view is held for one frame."""
        self.frame += 1
        out = []
        for pose in poses:
            continues = self._continues(pose, time) and not self._where_another_was(pose, time, RECENT)
            if self.confirm_count <= 1 or continues or self._confirmed(pose, time):
                out.append(pose)
                self.published[pose.tag_id] = Published(pose.x, pose.y, time)
                self.seen.pop(pose.tag_id, None)
        problems = []
        for tag_id, seen in list(self.seen.items()):
            if seen[-1][0] <= self.frame - self.confirm_frames:
                del self.seen[tag_id]
                problems.append(Problem('not confirmed', 'tag %d seen at (%.3f, %.3f) m in %d frame(s), never confirmed '
                                        '(%d of %d frames near one place, not where another tag was): a misread? '
                                        'dropped' % (tag_id, seen[-1][2], seen[-1][3], len(seen), self.confirm_count,
                                                     self.confirm_frames)))
        for tag_id in [t for t, last in self.published.items() if time - last.time > 10 * self.lost_after]:
            del self.published[tag_id]
        return out, problems
