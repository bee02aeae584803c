"""The robot_localization keys the built-in fusion reads (the same ukf_tycho.yaml), checked once."""
import collections
import re
import xml.etree.ElementTree as ElementTree

import numpy as np
import yaml

from tycho_common.checks import STAMP_PARAMS
from tycho_common.health import DIAGNOSTIC_PARAMS
from tycho_common.params import Param, non_negative, positive
from tycho_fusion.engine import CONFIRM_TIMEOUT, FORGET_TIMEOUT, JUMP_DISTANCE, MAX_SPEED, MAX_TURN_RATE
from tycho_fusion.filter import planar_part
from tycho_fusion.intake import VIEW_MARGIN

Sensor = collections.namedtuple('Sensor', 'name topic differential pose_positions')
Sensor.__doc__ = """An odomN input: topic as configured (e.g. camera_0/odom), whether differential, and
which of (x, y, yaw) it fuses (positions 0, 1, 2)."""

FusionConfig = collections.namedtuple('FusionConfig', 'frequency world_frame base_link_prefix '
                                      'publish_tf sensors process_noise initial_covariance')

# robot_localization's built-in default (used when the key is absent).
DEFAULT_PROCESS_NOISE = (0.05, 0.05, 0.06, 0.03, 0.03, 0.06, 0.025, 0.025, 0.04, 0.01, 0.01, 0.02,
                         0.01, 0.01, 0.015)
POSE_FULL = (0, 1, 5)   # x, y, yaw in robot_localization's order
_CONFIG_NAMES = ('x', 'y', 'z', 'roll', 'pitch', 'yaw', 'vx', 'vy', 'vz', 'vroll', 'vpitch', 'vyaw',
                 'ax', 'ay', 'az')


#: The built-in fusion's own parameters (robot_localization's keys are fusion_config's).
FUSION_PARAMS = (
    Param('tags', list(range(50)), list, 'tag IDs to fuse (one filter each)'),
    Param('arena', '', str, 'arena description: one odomN input per camera of it; empty: the odomN inputs of the '
          'configuration as written'),
    Param('stale_timeout', 1.0, float, 's without any measurement after which a tag stops drifting '
          '(velocities zeroed, pose held, covariance growing)', non_negative),
    Param('forget_timeout', FORGET_TIMEOUT, float, 's without any measurement after which a tag is no longer '
          'published (until it is seen again)', positive),
    Param('confirm_timeout', CONFIRM_TIMEOUT, float, 's a new track waits for a pose of a later image that '
          'confirms it; unconfirmed, it is dropped unpublished', positive),
    Param('jump_distance', JUMP_DISTANCE, float, 'm: an absolute pose farther than this from the prediction, '
          'plus max_speed × the time since the tag\'s last accepted pose, is rejected (a misread tag)', positive),
    Param('max_speed', MAX_SPEED, float, 'm/s: fastest a robot moves (e-puck: 0.13)', positive),
    Param('max_turn_rate', MAX_TURN_RATE, float, 'rad/s: fastest a robot turns', positive),
    Param('view_margin', VIEW_MARGIN, float, 'm a pose may lie outside its camera\'s view outline',
          non_negative),
    Param('leave_out_inconsistent', True, bool, 'leave out the frames of a camera the consistency monitor has in '
          'ERROR on /diagnostics'),
) + STAMP_PARAMS + DIAGNOSTIC_PARAMS


class FusionConfigError(ValueError):
    """A configuration the built-in fusion cannot serve."""


def fusion_config(params):
    """FusionConfig from robot_localization parameters ({key: value}, as in ukf_tycho.yaml)."""
    if params.get('two_d_mode') is not True:
        raise FusionConfigError('the built-in fusion needs two_d_mode: true (use robot_localization '
                                'for 3-D)')
    frequency = float(params.get('frequency', 30.0))
    if frequency <= 0:
        raise FusionConfigError('frequency must be > 0')
    odom_frame = params.get('odom_frame', 'odom')
    world_frame = params.get('world_frame', odom_frame)
    if world_frame != odom_frame:
        raise FusionConfigError('the built-in fusion needs world_frame = odom_frame (%r, %r)'
                                % (world_frame, odom_frame))
    sensors = []
    index = 0
    while 'odom%d' % index in params:
        name = 'odom%d' % index
        flags = list(params.get(name + '_config', [False] * 15))
        if len(flags) != 15:
            raise FusionConfigError('%s_config needs 15 booleans' % name)
        used = [_CONFIG_NAMES[i] for i, flag in enumerate(flags) if flag]
        unsupported = [n for n in used if n not in ('x', 'y', 'yaw', 'z', 'roll', 'pitch')]
        if unsupported:
            raise FusionConfigError('%s_config fuses %s: the built-in fusion takes x, y, yaw from odometry '
                                    'poses only (use robot_localization)' % (name, ', '.join(unsupported)))
        if params.get(name + '_relative', False):
            raise FusionConfigError('%s_relative is not supported by the built-in fusion' % name)
        positions = tuple(k for k, i in enumerate(POSE_FULL) if flags[i])
        if positions:
            sensors.append(Sensor(name, str(params[name]), bool(params.get(name + '_differential', False)),
                                  positions))
        index += 1
    for key in ('pose0', 'twist0', 'imu0'):
        if key in params:
            raise FusionConfigError('%s inputs are not supported by the built-in fusion' % key)
    if not sensors:
        raise FusionConfigError('no odomN input fuses x, y or yaw')
    noise = params.get('process_noise_covariance', DEFAULT_PROCESS_NOISE)
    initial = params.get('initial_estimate_covariance', [1e-9] * 15)
    for key, value in (('process_noise_covariance', noise), ('initial_estimate_covariance', initial)):
        if np.size(value) not in (15, 225):
            raise FusionConfigError('%s needs 225 numbers (15 × 15)' % key)
    return FusionConfig(frequency=frequency,
                        world_frame=world_frame,
                        base_link_prefix=str(params.get('base_link_frame', 'base_link')),
                        publish_tf=bool(params.get('publish_tf', True)),
                        sensors=tuple(sensors),
                        process_noise=planar_part(noise),
                        initial_covariance=planar_part(initial))


def camera_inputs(params, camera_names, topic='%s/odom'):
    """robot_localization parameters `params` with one odomK input per camera of an arena description,
    in its order: camera k's topic is `topic` % its name, and its settings (odomK_config, _differential,
    ...) are the configuration's odomK ones where it has an odomK, else odom0's. A configuration written
    for the shipped arena thus serves any number of cameras: with every camera absolute, as in ukf_tycho_absolute.yaml,
    each new camera is fused like the others."""
    if 'odom0' not in params:
        raise FusionConfigError('the configuration has no odom0 input to take the cameras\' settings from')
    odom = re.compile(r'^odom(\d+)(_.*)?$')
    settings = collections.defaultdict(dict)
    out = {}
    for key, value in params.items():
        match = odom.match(key)
        if match:
            settings[int(match.group(1))][match.group(2) or ''] = value
        else:
            out[key] = value
    for k, name in enumerate(camera_names):
        source = settings[k] if k in settings else settings[0]
        for suffix, value in source.items():
            out['odom%d%s' % (k, suffix)] = topic % name if suffix == '' else value
    return out


def robot_localization_nodes(names, settings, tags, root):
    """robot_localization's filter of each tag j (ukf_localization_node ukf_se in namespace epuck_j) added
    to `root`: `settings` (ukf_tycho_absolute.yaml's keys) with base_link_frame base_link_j and one input
    per camera of `names`, /NAME/epuck_j/odom (tycho_fusion.config.camera_inputs)."""
    for j in tags:
        params = camera_inputs(settings, names, '/%%s/epuck_%d/odom' % j)
        params['base_link_frame'] = '%s_%d' % (settings.get('base_link_frame', 'base_link'), j)
        node = ElementTree.SubElement(root, 'node', pkg='robot_localization', type='ukf_localization_node',
                                      name='ukf_se', ns='epuck_%d' % j, clear_params='true', output='screen')
        ElementTree.SubElement(node, 'rosparam').text = yaml.safe_dump(params, default_flow_style=None)


def camera_namespace(sensor_topic):
    """The camera namespace of an odomN topic as configured (camera_0/odom → /camera_0)."""
    head = sensor_topic.strip('/').rpartition('/')[0]
    return '/' + head if head else ''


def frames_topic(sensor_topic):
    """Where the fusion reads an odomN camera's frames (camera_0/odom → /camera_0/tag_poses)."""
    return camera_namespace(sensor_topic) + '/tag_poses'


def view_topic(sensor_topic):
    """Where that camera's view outline is (camera_0/odom → /camera_0/view)."""
    return camera_namespace(sensor_topic) + '/view'
