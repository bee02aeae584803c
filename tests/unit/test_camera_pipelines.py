"""The per-camera launch tree that the cameras node builds from an arena description, and RViz's
configuration for its cameras."""
import os
import xml.etree.ElementTree as ElementTree

import pytest
import rospkg
import yaml

from tycho_common.arena import ArenaError, arena_from_document
from tycho_launchers.pipelines import camera_pipelines_xml, pipelines_xml_of
from tycho_launchers.rviz import rviz_config

LAUNCHERS = rospkg.RosPack().get_path('tycho_launchers')

FIVE = arena_from_document({'cameras': [
    {'name': 'centre', 'vimba': {'ip': '10.0.0.1', 'guid': 'G-1', 'exposure': 20000}, 'video': '/v/centre.mkv'},
    {'name': 'north', 'vimba': {'ip': '10.0.0.2', 'guid': 'G-2'}},
    {'name': 'east', 'vimba': {'ip': '10.0.0.3', 'guid': 'G-3'}, 'intrinsics': 'lenses/east.yaml'},
    {'name': 'south', 'vimba': {'ip': '10.0.0.4', 'guid': 'G-4'}, 'video': 1},
    {'name': 'west', 'vimba': {'ip': '10.0.0.5', 'guid': 'G-5', 'iris_mode': 'Disabled'}}]}, '/lab/arena.yaml')


def tree(shared, only=(), arena=FIVE):
    root = ElementTree.fromstring(camera_pipelines_xml(arena, '/l/pipeline.launch', shared, only, '/l/mono.launch'))
    cameras = {}
    for group in root:
        assert group.tag == 'group'
        includes = {inc.get('file'): {a.get('name'): a.get('value') for a in inc} for inc in group}
        cameras[group.get('ns')] = includes
    return cameras


def test_each_camera_gets_its_namespace_the_shared_arguments_and_its_own():
    cameras = tree({'camera': 'sim', 'crop': False, 'video_fps': 15, 'calibration_dir': '/c'})
    assert list(cameras) == ['centre', 'north', 'east', 'south', 'west']
    for index, (name, includes) in enumerate(cameras.items()):
        assert list(includes) == ['/l/pipeline.launch']          # no Vimba driver for the simulator
        args = includes['/l/pipeline.launch']
        assert (args['index'], args['name'], args['camera'], args['crop'], args['video_fps']) == \
            (str(index), name, 'sim', 'false', '15')
    assert cameras['east']['/l/pipeline.launch']['intrinsics'] == '/lab/lenses/east.yaml'
    assert cameras['north']['/l/pipeline.launch']['intrinsics'] == '/lab/north_calibration.yaml'


def test_vimba_cameras_get_their_driver_with_the_description_settings():
    cameras = tree({'camera': 'vimba'})
    driver = cameras['centre']['/l/mono.launch']
    assert driver == {'ip': '10.0.0.1', 'guid': 'G-1', 'exposure': '20000', 'frame_id': 'centre',
                      'camera_info_url': 'file:///lab/centre_calibration.yaml'}
    assert cameras['west']['/l/mono.launch']['iris_mode'] == 'Disabled'
    assert list(cameras['west']) == ['/l/mono.launch', '/l/pipeline.launch']
    bare = arena_from_document({'cameras': [{'name': 'a'}]}, '/lab/arena.yaml')
    with pytest.raises(ArenaError, match='camera a has no vimba settings'):
        tree({'camera': 'vimba'}, arena=bare)


def test_videos_from_the_command_line_replace_the_description_and_cameras_without_one_are_left_out():
    described = tree({'camera': 'video'})
    assert list(described) == ['centre', 'south']
    assert described['south']['/l/pipeline.launch']['video'] == '1'
    given = tree({'camera': 'video', 'videos': ',/v/n.mkv,, ', 'camera_info_dir': '/info/'})
    assert list(given) == ['north']
    args = given['north']['/l/pipeline.launch']
    assert (args['video'], args['intrinsics']) == ('/v/n.mkv', '/info/north_calibration.yaml')
    assert 'videos' not in args and 'camera_info_dir' not in args
    # Off the end of the list: no video, even where the description has one (south's webcam 1).
    assert list(tree({'camera': 'video', 'videos': '/v/a.mkv'})) == ['centre']


def test_only_the_cameras_asked_for_and_unknown_names_refused():
    assert list(tree({'camera': 'sim'}, only=['west', 'north'])) == ['north', 'west']
    with pytest.raises(ArenaError, match="no camera top, side .*centre, north"):
        tree({'camera': 'sim'}, only=['top', 'side'])


def test_values_are_escaped():
    cameras = tree({'camera': 'sim', 'calibration_dir': '/a "b" <&>'})
    assert cameras['centre']['/l/pipeline.launch']['calibration_dir'] == '/a "b" <&>'


def test_rviz_shows_every_camera_of_the_description():
    with open(os.path.join(LAUNCHERS, 'config', 'rviz_cameras.rviz')) as stream:
        shipped = stream.read()
    names = [c.name for c in FIVE.cameras]
    config = yaml.safe_load(rviz_config(shipped, names))
    displays = config['Visualization Manager']['Displays']
    images = [d for d in displays if d['Class'] == 'rviz/Image']
    assert [d['Image Topic'] for d in images] == ['/%s/camera/image_rect_color' % n for n in names]
    assert [d['Name'] for d in images] == names and all(d['Transport Hint'] == 'raw' for d in images)
    original = yaml.safe_load(shipped)['Visualization Manager']
    # Everything else as shipped: the grid first, then the images, the robots' frames and the markers.
    assert [d['Class'] for d in displays] == ['rviz/Grid'] + ['rviz/Image'] * 5 + ['rviz/TF', 'rviz/MarkerArray']
    assert config['Visualization Manager']['Views'] == original['Views']
    assert config['Visualization Manager']['Global Options']['Fixed Frame'] == 'odom'
    with pytest.raises(ValueError, match='no rviz/Image display'):
        rviz_config('Visualization Manager: {Displays: []}', names, 'x.rviz')


def test_rviz_is_started_with_the_generated_configuration(tmp_path):
    path = str(tmp_path / 'tycho' / 'rviz.rviz')
    _, xml = pipelines_xml_of({'args': {'camera': 'sim'}, 'rviz': True}, os.path.join(LAUNCHERS, 'launch'), path)
    (node,) = [n for n in ElementTree.fromstring(xml) if n.tag == 'node']
    assert (node.get('pkg'), node.get('args')) == ('rviz', '-d ' + path)
    shown = [d['Image Topic'] for d in yaml.safe_load(open(path).read())['Visualization Manager']['Displays']
             if d['Class'] == 'rviz/Image']
    assert shown == ['/camera_%d/camera/image_rect_color' % i for i in range(3)]
