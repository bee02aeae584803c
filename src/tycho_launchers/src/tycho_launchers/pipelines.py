"""What an arena description has one of per camera, as a roslaunch tree: for each camera, in its
namespace, its source (the Vimba driver with the description's settings, when camera is vimba) and
one include of a per-camera launch file (camera_pipeline.launch, or a calibration's) with the
arguments every camera shares and its own: index, name, video, intrinsics; and robot_localization's
filters, one per tag, each with one odomN input per camera. roslaunch cannot loop over a list it
reads from a file, so the tree is written here and handed to roslaunch's API (nodes/cameras)."""
import os
import xml.etree.ElementTree as ElementTree

import yaml

from tycho_common.arena import ArenaError, camera_names, load_arena
from tycho_common.files import write_atomically
from tycho_fusion.config import FusionConfigError, robot_localization_nodes
from tycho_launchers.rviz import rviz_config


def launch_value(value):
    """A YAML value as roslaunch writes it in an argument."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    return str(value)


def selected_cameras(arena, only=()):
    """The cameras of `arena` named in `only` (all when empty), in the description's order."""
    names = [camera.name for camera in arena.cameras]
    unknown = [name for name in only if name not in names]
    if unknown:
        raise ArenaError('arena description %s has no camera %s (it has %s)'
                         % (arena.path, ', '.join(unknown), ', '.join(names)))
    return [camera for camera in arena.cameras if not only or camera.name in only]


def camera_args(camera, shared):
    """The arguments of `camera`'s include: the shared ones, then its own (index, name, video,
    intrinsics). Videos given on the command line (shared 'videos', one per camera in the
    description's order; a camera left empty or off the end has none) replace the description's;
    a camera_info_dir replaces the description's intrinsics by <dir>/<name>_calibration.yaml."""
    args = {k: launch_value(v) for k, v in shared.items() if k not in ('videos', 'camera_info_dir')}
    videos = [v.strip() for v in str(shared.get('videos', '')).split(',')] if shared.get('videos') else None
    video = camera.video if videos is None else (videos[camera.index] if camera.index < len(videos) else '')
    info_dir = str(shared.get('camera_info_dir', '') or '')
    args.update(index=str(camera.index), name=camera.name, video=video,
                intrinsics='%s/%s_calibration.yaml' % (info_dir.rstrip('/'), camera.name) if info_dir
                else camera.intrinsics)
    return args


def camera_pipelines_xml(arena, pipeline_file, shared, only=(), vimba_file=None, root=None):
    """The launch XML of every selected camera's pipeline (added to `root`, an ElementTree 'launch'
    element, if given). A camera:=video camera without a video is left out (a lab may film with fewer
    cameras than the arena has)."""
    cameras = selected_cameras(arena, only)
    kind = launch_value(shared.get('camera', ''))
    root = ElementTree.Element('launch') if root is None else root
    for camera in cameras:
        args = camera_args(camera, shared)
        if kind == 'video' and not args['video']:
            continue
        group = ElementTree.SubElement(root, 'group', ns=camera.name)
        if kind == 'vimba':
            if not camera.vimba:
                raise ArenaError('arena description %s: camera %s has no vimba settings (ip, guid) for camera:=vimba'
                                 % (arena.path, camera.name))
            driver = ElementTree.SubElement(group, 'include', file=vimba_file)
            settings = dict(camera.vimba, frame_id=camera.name, camera_info_url='file://' + args['intrinsics'])
            for key, value in settings.items():
                ElementTree.SubElement(driver, 'arg', name=key, value=launch_value(value))
        include = ElementTree.SubElement(group, 'include', file=pipeline_file)
        for key, value in args.items():
            ElementTree.SubElement(include, 'arg', name=key, value=value)
    return ElementTree.tostring(root, encoding='unicode')


def pipelines_xml_of(params, launch_dir, rviz_file=None):
    """(the cameras started, launch XML) of the cameras node's parameters {arena, pipeline, args, only,
    robot_localization: {config, first_tag, last_tag}, rviz, rviz_config}; the per-camera launch file
    and mono_camera.launch are found in `launch_dir` unless given as paths. With rviz, RViz's
    configuration for every camera of the description is written to `rviz_file`."""
    arena = load_arena(params.get('arena') or None)
    pipeline = os.path.join(launch_dir, params.get('pipeline') or 'camera_pipeline.launch')
    only = [str(name).strip() for name in params.get('only') or [] if str(name).strip()]
    root = ElementTree.Element('launch')
    camera_pipelines_xml(arena, pipeline, params.get('args') or {}, only, os.path.join(launch_dir, 'mono_camera.launch'),
                         root)
    fusion = params.get('robot_localization')
    if fusion:
        try:
            with open(fusion['config']) as stream:
                settings = yaml.safe_load(stream)
            tags = range(int(fusion['first_tag']), int(fusion['last_tag']) + 1)
            robot_localization_nodes(camera_names(arena), settings, tags, root)
        except (OSError, yaml.YAMLError, KeyError, TypeError, ValueError, FusionConfigError) as error:
            raise ArenaError('robot_localization configuration %s: %s' % (fusion, error))
    if params.get('rviz'):
        source = params.get('rviz_config') or os.path.join(os.path.dirname(launch_dir), 'config', 'rviz_cameras.rviz')
        try:
            with open(source) as stream:
                text = rviz_config(stream.read(), camera_names(arena), source)
        except (OSError, yaml.YAMLError, KeyError, TypeError, ValueError) as error:
            raise ArenaError('RViz configuration %s: %s' % (source, error))
        write_atomically(rviz_file, text)
        ElementTree.SubElement(root, 'node', pkg='rviz', type='rviz', name='rviz', args='-d ' + rviz_file)
    return selected_cameras(arena, only), ElementTree.tostring(root, encoding='unicode')
