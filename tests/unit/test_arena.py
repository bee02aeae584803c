"""The arena description: the shipped one, file names, every refusal naming what to change, and no
list of cameras anywhere else."""
import os
import re

import pytest
import yaml

from tycho_common.arena import ArenaError, arena_from_document, default_arena_file, load_arena
from tycho_launchers.pipelines import selected_cameras
from tycho_sim.arena import load_layout

WORKSPACE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_the_shipped_description_is_the_report_arena():
    arena = load_arena()
    assert arena.path == default_arena_file()
    assert [c.name for c in arena.cameras] == ['camera_0', 'camera_1', 'camera_2']
    assert [c.index for c in arena.cameras] == [0, 1, 2]
    assert arena.area_size == (3.0, 3.0)
    assert arena.cameras[0].vimba == {'ip': '192.168.1.198', 'guid': '02-2151A-16353', 'iris_mode': 'Disabled'}
    for camera in arena.cameras:
        assert camera.intrinsics == os.path.join(os.path.dirname(arena.path), camera.name + '_calibration.yaml')
        assert os.path.isfile(camera.sim.lens)
        assert 2.0 < camera.sim.position[2] < 3.5


def test_the_simulator_places_the_cameras_it_describes():
    area, cameras = load_layout()
    arena = load_arena()
    assert area == arena.area_size
    for camera, entry in zip(cameras, arena.cameras):
        assert camera.name == entry.name
        assert camera.position.tolist() == list(entry.sim.position)


def test_file_names_are_relative_to_the_description_or_in_a_package(tmp_path):
    document = {'cameras': [{'name': 'top', 'intrinsics': 'lenses/top.yaml',
                             'sim': {'position': [0, 0, 2.5], 'lens': 'package://tycho_sim/config/camera_2_calibration.yaml'}},
                            {'name': 'side', 'intrinsics': '/abs/side.yaml'}]}
    arena = arena_from_document(document, str(tmp_path / 'arena.yaml'))
    assert arena.cameras[0].intrinsics == str(tmp_path / 'lenses' / 'top.yaml')
    assert arena.cameras[0].sim.lens.endswith(os.path.join('tycho_sim', 'config', 'camera_2_calibration.yaml'))
    assert os.path.isfile(arena.cameras[0].sim.lens)
    assert arena.cameras[0].sim.tilt == (0.0, 0.0) and arena.cameras[0].sim.yaw == 0.0
    assert arena.cameras[1].intrinsics == '/abs/side.yaml' and arena.cameras[1].sim is None
    assert [c.index for c in selected_cameras(arena, ['side'])] == [1]
    with pytest.raises(ArenaError, match="no camera front .*top, side"):
        selected_cameras(arena, ['front'])


@pytest.mark.parametrize('document, message', [
    (None, 'non-empty list "cameras"'),
    ({'cameras': []}, 'non-empty list "cameras"'),
    ({'cameras': [{'name': 'a'}], 'area_size': [3, 0]}, 'area_size'),
    ({'cameras': ['camera_0']}, 'camera 0: not a mapping'),
    ({'cameras': [{'name': '0cam'}]}, "name '0cam' is not a ROS name"),
    ({'cameras': [{'name': 'a/b'}]}, 'is not a ROS name'),
    ({'cameras': [{'name': 'a'}, {'name': 'a'}]}, 'camera a: named twice'),
    ({'cameras': [{'name': 'a', 'ip': '1.2.3.4'}]}, r'camera a: unknown key\(s\) ip'),
    ({'cameras': [{'name': 'a', 'vimba': {'ip': [1]}}]}, 'vimba must map'),
    ({'cameras': [{'name': 'a', 'video': [1]}]}, 'video must be'),
    ({'cameras': [{'name': 'a', 'sim': {'position': [0, 0]}}]}, 'camera a: sim: position'),
    ({'cameras': [{'name': 'a', 'sim': {'position': [0, 0, -1]}}]}, 'z above the floor'),
    ({'cameras': [{'name': 'a', 'sim': {'position': [0, 0, 2], 'tilt': [0, 1.0], 'lens': 'x'}}]}, 'tilt'),
    ({'cameras': [{'name': 'a', 'sim': {'position': [0, 0, float('nan')]}}]}, 'position'),
    ({'cameras': [{'name': 'a', 'sim': {'position': [0, 0, 10 ** 400]}}]}, 'position'),
    ({'cameras': [{'name': 'a', 'sim': {'position': [0, 0, 2]}}]}, 'lens must name'),
    ({'cameras': [{'name': 'a', 'sim': {'position': [0, 0, 2], 'lens': 'x', 'height': 2}}]}, r'unknown key\(s\) height'),
    ({'cameras': [{'name': 'c%d' % k} for k in range(65)]}, 'at most 64'),
])
def test_a_wrong_description_is_refused_saying_what_and_where(document, message):
    with pytest.raises(ArenaError, match=message) as error:
        arena_from_document(document, '/lab/arena.yaml')
    assert str(error.value).startswith('arena description /lab/arena.yaml: ')


def test_a_file_of_a_package_that_is_not_there_is_refused():
    with pytest.raises(ArenaError, match="no ROS package 'tycho_lenses'"):
        arena_from_document({'cameras': [{'name': 'a', 'sim': {'position': [0, 0, 2],
                                                              'lens': 'package://tycho_lenses/a.yaml'}}]}, '/l/a.yaml')


def test_an_unreadable_description_is_refused(tmp_path):
    with pytest.raises(ArenaError, match='cannot be read'):
        load_arena(str(tmp_path / 'missing.yaml'))
    broken = tmp_path / 'broken.yaml'
    broken.write_text('cameras: [name: a')
    with pytest.raises(ArenaError, match='cannot be read'):
        load_arena(str(broken))


def test_the_simulator_refuses_a_camera_it_cannot_place(tmp_path):
    path = tmp_path / 'arena.yaml'
    path.write_text(yaml.safe_dump({'cameras': [{'name': 'real_only', 'vimba': {'ip': '10.0.0.2'}}]}))
    with pytest.raises(ArenaError, match='camera real_only has no sim block'):
        load_layout(str(path))


# Files that name cameras, and why: the descriptions are the list; the other two are templates in the
# original's form that the launch makes again for the arena's cameras (test_camera_pipelines: RViz's
# image displays; test_launch_files: robot_localization's odomN inputs).
CAMERA_LISTS = {'config/arena.yaml', 'config/arena_1.yaml', 'config/arena_5.yaml', 'config/rviz_cameras.rviz',
                'config/ukf_tycho.yaml', 'config/ukf_tycho_absolute.yaml'}
COUNT_OF_THREE = re.compile(r'\b(three|3) (?!or more)([a-z-]+ ){0,3}cameras\b', re.IGNORECASE)


def test_no_list_or_count_of_cameras_outside_the_arena_descriptions():
    source = os.path.join(WORKSPACE, 'src')
    found = []
    for directory, _, files in os.walk(source):
        for name in files:
            path = os.path.join(directory, name)
            relative = os.path.relpath(path, os.path.join(source, 'tycho_launchers'))
            if name.endswith('.md') or relative in CAMERA_LISTS:
                continue
            with open(path, 'rb') as stream:
                text = stream.read().decode('utf-8', 'replace')
            names = sorted(set(re.findall(r'\bcamera_\d+\b', text)))
            if len(names) > 1:
                found.append('%s names %s' % (path, ', '.join(names)))
            found += ['%s: "%s"' % (path, m.group(0)) for m in COUNT_OF_THREE.finditer(text)]
    assert not found, found
