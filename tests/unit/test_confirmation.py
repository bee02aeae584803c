"""Per-camera ID confirmation: what a camera publishes of the tags it detects (misread IDs never reach
a robot), and the size and nesting checks."""
import math

import numpy as np
import pytest

from tycho_transformer.confirmation import IdConfirmation, marker_checks
from tycho_transformer.transform import Calibration, TagPose, measurement_covariance

FRAME = 1 / 15.0


class Camera(object):
    """Feeds frames of {tag id: (x, y)} to one camera's IdConfirmation; records what it publishes."""

    def __init__(self, **settings):
        self.confirmation = IdConfirmation(**settings)
        self.time, self.problems = 10.0, []

    def frame(self, tags, dt=FRAME):
        self.time += dt
        poses = [TagPose(tag_id, x, y, 0.0) for tag_id, (x, y) in tags.items()]
        out, problems = self.confirmation.plausible(poses, self.time)
        self.problems += problems
        return sorted(p.tag_id for p in out)


def test_a_new_tag_is_published_from_its_second_frame():
    camera = Camera()
    assert camera.frame({3: (0.5, 0.5)}) == []
    assert camera.frame({3: (0.505, 0.5)}) == [3]           # one frame of latency
    assert camera.frame({3: (0.51, 0.5)}) == [3]
    assert camera.problems == []
    assert Camera(confirm_count=1).frame({3: (0.5, 0.5)}) == [3]   # confirmation off


def test_a_tag_seen_in_2_of_3_frames_is_confirmed_a_single_misread_never():
    camera = Camera()
    assert camera.frame({5: (0.0, 0.0)}) == [] and camera.frame({}) == []
    assert camera.frame({5: (0.004, 0.0)}) == [5]
    for _ in range(4):
        assert camera.frame({5: (0.004, 0.0), 37: (1.0, 1.0)} if _ == 0 else {5: (0.004, 0.0)}) == [5]
    assert [p.kind for p in camera.problems] == ['not confirmed'] and 'tag 37' in camera.problems[0].text
    # Seen twice but not near one place: not confirmed either.
    assert camera.frame({40: (1.0, 1.0)}) == [] and camera.frame({40: (1.3, 1.0)}) == []


def test_a_jump_is_held_back_until_the_new_place_is_confirmed():
    camera = Camera()
    camera.frame({7: (0.0, 0.0)})
    assert camera.frame({7: (0.0, 0.0)}) == [7]
    assert camera.frame({7: (2.46, 0.0)}) == []             # farther than a robot moves in a frame
    assert camera.frame({7: (0.005, 0.0)}) == [7]           # back where it was: it continues
    # Moved by hand to the other end of the arena: published from its second frame there.
    assert camera.frame({7: (1.5, 1.0)}) == [] and camera.frame({7: (1.5, 1.0)}) == [7]


def test_a_robot_reappearing_after_leaving_the_view():
    camera = Camera()
    camera.frame({4: (1.0, 0.0)})
    assert camera.frame({4: (1.0, 0.0)}) == [4]
    for _ in range(5):
        assert camera.frame({}) == []
    assert camera.frame({4: (1.03, 0.0)}) == [4]            # back after 0.4 s, within a robot's reach
    for _ in range(30):
        assert camera.frame({}) == []
    assert camera.frame({4: (1.2, 0.1)}) == []              # after 2 s it is new again: one frame
    assert camera.frame({4: (1.2, 0.1)}) == [4]


def test_two_robots_swapped():
    camera = Camera()
    a, b = (0.0, 0.0), (0.3, 0.0)
    camera.frame({1: a, 2: b})
    assert camera.frame({1: a, 2: b}) == [1, 2]
    # Their IDs read the other way round (a misread of both): neither is published, however often it
    # repeats, while the camera has just seen the other tag there.
    assert camera.frame({1: b, 2: a}) == [] and camera.frame({1: b, 2: a}) == []
    assert camera.frame({1: a, 2: b}) == [1, 2]
    # Really swapped while out of view for longer than lost_after: confirmed at their new places.
    for _ in range(20):
        camera.frame({})
    assert camera.frame({1: b, 2: a}) == [] and camera.frame({1: b, 2: a}) == [1, 2]


def test_a_tag_misread_as_another_id_where_it_stands_is_not_published():
    camera = Camera()
    camera.frame({2: (0.5, 0.5), 17: (-1.0, 1.0)})
    assert camera.frame({2: (0.5, 0.5), 17: (-1.0, 1.0)}) == [2, 17]
    # Robot 2's tag decoded as 17, frame after frame (robot 17 out of this camera's view meanwhile).
    assert [camera.frame({17: (0.501, 0.5)}) for _ in range(4)] == [[]] * 4


def test_a_neighbour_misread_as_a_tag_last_seen_a_while_ago_does_not_continue_it():
    camera = Camera()
    camera.frame({2: (0.5, 0.5), 17: (0.62, 0.5)})
    assert camera.frame({2: (0.5, 0.5), 17: (0.62, 0.5)}) == [2, 17]
    for _ in range(10):                                     # robot 17 out of view (or missed) for 0.7 s
        assert camera.frame({2: (0.5, 0.5)}) == [2]
    # Robot 2's tag decoded as 17: within what robot 17 could have covered since, but where robot 2 is.
    assert camera.frame({17: (0.5, 0.5)}) == []
    assert camera.frame({2: (0.5, 0.5)}) == [2]
    # Robot 17 itself back next to robot 2, a tag's width away: it continues.
    assert camera.frame({2: (0.5, 0.5), 17: (0.58, 0.5)}) == [2, 17]


def test_markers_of_the_wrong_size_or_inside_another_are_not_tags():
    def square(cx, cy, side):
        h = side / 2
        return [[cx - h, cy + h], [cx + h, cy + h], [cx + h, cy - h], [cx - h, cy - h]]
    corners = np.array([square(0, 0, 0.04), square(0.5, 0, 0.025), square(1, 0, 0.06), square(0.003, 0.002, 0.035),
                        square(1.5, 0, 0.045)])
    keep, problems = marker_checks([13, 37, 8, 9, 10], corners, 0.04, 0.25)
    assert keep.tolist() == [True, False, False, False, True]
    assert sorted(p.kind for p in problems) == ['inside another marker', 'not a tag\'s size', 'not a tag\'s size']
    assert any('tag 37: a marker 25.0 mm wide' in p.text for p in problems)
    assert marker_checks([1, 2], np.array([square(0, 0, 0.04), square(0.004, 0.0, 0.04)])[:, ::-1], 0.04, 0.25)[0].all()


def test_covariance_follows_the_camera_resolution_and_yaw_estimate():
    fine = Calibration(-800.0, 600.0, 0.1, 0.002)
    coarse = fine._replace(scale_factor=0.0025)
    cov = measurement_covariance(fine, 0.04, 'top_edge', 0.15)
    assert cov[0] == cov[4] == pytest.approx((0.15 * 0.002 / 2) ** 2) and cov[1] == cov[2] == 0.0
    assert cov[8] == pytest.approx((math.sqrt(2) * 0.15 / 20.0) ** 2)          # 20 px marker side
    assert measurement_covariance(fine, 0.04, 'square_fit', 0.15)[8] == pytest.approx(cov[8] / 4)
    assert measurement_covariance(coarse, 0.04, 'top_edge', 0.15)[0] > cov[0]


def test_covariance_adds_what_the_calibration_leaves_uncertain():
    from tycho_common.camera_model import CameraModel
    from tycho_sim.arena import load_layout
    camera = load_layout()[1][2]
    values = camera.model_in_arena((0.0, 0.0, 0.0), 0.14).to_values()
    unknown = CameraModel.from_values(values)
    assert unknown.uncertainty == 0.0
    known = CameraModel.from_values(dict(values, fit={'view_error_mm': 0.5}))
    assert known.uncertainty == pytest.approx(5e-4)
    base, worse = (measurement_covariance(m, 0.04, 'square_fit', 0.15) for m in (unknown, known))
    assert worse[0] == worse[4] == pytest.approx(base[0] + 0.25e-6) and worse[8] == base[8]
    # A file's odd value is no uncertainty rather than a broken camera.
    assert CameraModel.from_values(dict(values, fit={'view_error_mm': float('nan')})).uncertainty == 0.0
