"""The arena description: the one list of the arena's cameras, and what each tool needs to know of
each (tycho_launchers/config/arena.yaml; docs/arena.md). Every tool that needs the cameras reads it
here: the launch of the camera pipelines, the fusion's inputs, the calibration supervisors, the
simulator, the recorder and the ArUco analysis.

    area_size: [3.0, 3.0]          # m, the tracked area (the simulator's floor)
    cameras:
      - name: camera_0             # ROS name: the camera's namespace and tf frame
        vimba: {ip: ..., guid: ...}   # arguments of mono_camera.launch (avt_vimba_camera)
        video: /data/run_0.mkv     # a video file or webcam (camera:=video), optional
        intrinsics: camera_0_calibration.yaml   # camera_calibration's file; default <name>_calibration.yaml
        sim: {position: [x, y, z], yaw: rad, tilt: [rad, rad], lens: package://tycho_sim/config/...}
        record_video: true         # the recorder's video bag holds this camera's images (default false)

Relative file names are relative to the description's directory; `package://<package>/<path>` is a
file of a ROS package, as camera_info_manager reads them.
"""
import collections
import os
import re

import yaml

from tycho_common.checks import finite_numbers
from tycho_common.params import Param
from tycho_common.paths import package_dir

ArenaCamera = collections.namedtuple('ArenaCamera', 'name index vimba video intrinsics sim record_video')
SimCamera = collections.namedtuple('SimCamera', 'position yaw tilt lens')
Arena = collections.namedtuple('Arena', 'path area_size cameras')

NAME = re.compile(r'^[A-Za-z][A-Za-z0-9_]*$')
MAX_CAMERAS = 64
_CAMERA_KEYS = {'name', 'vimba', 'video', 'intrinsics', 'sim', 'record_video'}
_SIM_KEYS = {'position', 'yaw', 'tilt', 'lens'}


def transformer_calibration_name(camera, since=None):
    """The file name of camera `camera`'s transformer calibration in a calibration directory:
    <camera>_transformer.yaml; with `since` (s from a run's start), the one that replaced it then:
    <camera>_transformer.<since>s.yaml."""
    return '%s_transformer.yaml' % camera if since is None else '%s_transformer.%.3fs.yaml' % (camera, since)


class ArenaError(ValueError):
    """An arena description that cannot be used; the text says where and what to change."""


def default_arena_file():
    """tycho_launchers/config/arena.yaml, the shipped description (the report's arena)."""
    return os.path.join(sibling_package_dir('tycho_launchers'), 'config', 'arena.yaml')


def sibling_package_dir(package):
    """Directory of another of the workspace's packages: beside this one in the source tree, else
    wherever ROS finds it."""
    here = package_dir('tycho_common', __file__)
    source = os.path.join(os.path.dirname(here), package)
    if os.path.isfile(os.path.join(source, 'package.xml')):
        return source
    import rospkg
    return rospkg.RosPack().get_path(package)


def resolve_file(value, base_dir):
    """A file name of the description as a path: package://pkg/rel, file:///abs, absolute, or
    relative to `base_dir`."""
    if value.startswith('package://'):
        package, _, rest = value[len('package://'):].partition('/')
        try:
            return os.path.join(sibling_package_dir(package), rest)
        except Exception as error:      # rospkg.ResourceNotFound, or no ROS package path at all
            raise ArenaError('%s: no ROS package %r (%s)' % (value, package, type(error).__name__))
    if value.startswith('file://'):
        return value[len('file://'):]
    return value if os.path.isabs(value) else os.path.join(base_dir, value)


def load_arena(path=None):
    """The Arena of the description at `path` (default: the shipped one)."""
    path = os.path.abspath(path or default_arena_file())
    try:
        with open(path) as stream:
            document = yaml.safe_load(stream)
    except (OSError, yaml.YAMLError) as error:
        raise ArenaError('arena description %s: cannot be read (%s)' % (path, error))
    return arena_from_document(document, path)


def arena_from_document(document, path):
    """The Arena of a parsed description (`path`: where it came from, for messages and file names)."""
    def fail(text):
        raise ArenaError('arena description %s: %s' % (path, text))

    if not isinstance(document, dict) or not isinstance(document.get('cameras'), list) or not document['cameras']:
        fail('needs a non-empty list "cameras"')
    area = document.get('area_size', [3.0, 3.0])
    if not (finite_numbers(area, 2) and all(v > 0 for v in area)):
        fail('area_size must be [length, width] in m, both positive')
    if len(document['cameras']) > MAX_CAMERAS:
        fail('%d cameras: at most %d' % (len(document['cameras']), MAX_CAMERAS))
    base = os.path.dirname(path)
    cameras = []
    for index, entry in enumerate(document['cameras']):
        where = 'camera %d' % index
        if not isinstance(entry, dict):
            fail('%s: not a mapping of %s' % (where, ', '.join(sorted(_CAMERA_KEYS))))
        name = entry.get('name')
        if not isinstance(name, str) or not NAME.match(name):
            fail('%s: name %r is not a ROS name (a letter, then letters, digits or _)' % (where, name))
        where = 'camera %s' % name
        unknown = sorted(set(entry) - _CAMERA_KEYS)
        if unknown:
            fail('%s: unknown key(s) %s (known: %s)' % (where, ', '.join(unknown), ', '.join(sorted(_CAMERA_KEYS))))
        if name in [c.name for c in cameras]:
            fail('%s: named twice' % where)
        vimba = entry.get('vimba') or {}
        if not isinstance(vimba, dict) or not all(isinstance(k, str) and isinstance(v, (str, int, float, bool))
                                                  for k, v in vimba.items()):
            fail('%s: vimba must map mono_camera.launch arguments to values' % where)
        video = entry.get('video', '')
        if not isinstance(video, (str, int)):
            fail('%s: video must be a file, a device or a webcam number' % where)
        record_video = entry.get('record_video', False)
        if not isinstance(record_video, bool):
            fail('%s: record_video must be true or false' % where)
        intrinsics = entry.get('intrinsics', '%s_calibration.yaml' % name)
        if not isinstance(intrinsics, str) or not intrinsics:
            fail('%s: intrinsics must be a file name' % where)
        cameras.append(ArenaCamera(name, index, dict(vimba), str(video), resolve_file(intrinsics, base),
                                   _sim_camera(entry.get('sim'), base, lambda text: fail('%s: sim: %s' % (where, text))),
                                   record_video))
    return Arena(path, (float(area[0]), float(area[1])), tuple(cameras))


def _sim_camera(entry, base, fail):
    if entry is None:
        return None
    if not isinstance(entry, dict):
        fail('not a mapping of position, yaw, tilt, lens')
    unknown = sorted(set(entry) - _SIM_KEYS)
    if unknown:
        fail('unknown key(s) %s (known: %s)' % (', '.join(unknown), ', '.join(sorted(_SIM_KEYS))))
    position, yaw, tilt = entry.get('position'), entry.get('yaw', 0.0), entry.get('tilt', [0.0, 0.0])
    if not finite_numbers(position, 3) or position[2] <= 0:
        fail('position must be [x, y, z] in m, z above the floor')
    if not finite_numbers([yaw], 1):
        fail('yaw must be a number (rad)')
    if not finite_numbers(tilt, 2) or max(abs(t) for t in tilt) > 0.5:
        fail('tilt must be [about image x, about image y] in rad, each within ±0.5')
    if not isinstance(entry.get('lens'), str):
        fail('lens must name the simulated lens\'s camera_info file')
    return SimCamera(tuple(float(v) for v in position), float(yaw), tuple(float(v) for v in tilt),
                     resolve_file(entry['lens'], base))


def camera_names(arena):
    return [camera.name for camera in arena.cameras]


#: The parameters of a node that works on every camera of the arena (or on those it is given).
ARENA_PARAMS = (
    Param('arena', '', str, 'arena description YAML whose cameras are meant; empty: tycho_launchers/config/arena.yaml'),
    Param('cameras', [], list, 'camera namespaces; empty: every camera of ~arena'),
)


def cameras_of_params(params, log_fatal, node):
    """The camera names that ARENA_PARAMS values select: ~cameras if given, else the description's; a
    description that cannot be used is one fatal line (`node`: who says it) and exit status 1."""
    given = [str(name).strip('/') for name in params['cameras'] if str(name).strip('/')]
    if given:
        return given
    try:
        return camera_names(load_arena(params['arena'] or None))
    except ArenaError as error:
        log_fatal('%s: %s' % (node, error))
        raise SystemExit(1)
