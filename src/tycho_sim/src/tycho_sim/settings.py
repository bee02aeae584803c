"""The simulator node's parameters, declared once, and the Arena they describe."""
from tycho_common.params import Param, non_negative, one_of, positive
from tycho_sim.arena import Arena
from tycho_sim.bumps import bumps_from_values, bumps_problem
from tycho_sim.render import CAMERA_OUTPUTS, PRESETS
from tycho_sim.world import DEFAULT_BOARD_POSE, SCENARIOS


def _pose(value):
    ok = len(value) == 3 and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
    return None if ok else 'must be [x, y, yaw] (metres, metres, radians)'


def _ids(value):
    ok = all(isinstance(v, int) and not isinstance(v, bool) and 0 <= v < 50 for v in value)
    if not ok or len(set(value)) != len(value):
        return 'must be distinct tag IDs of DICT_4X4_50 (0 … 49)'
    return None


def _resolution(value):
    ok = len(value) == 2 and all(isinstance(v, int) and v > 0 for v in value)
    return None if ok or value == [] else 'must be [width, height] in pixels, or [] for the calibrated size'


def _outages(value):
    ok = all(isinstance(o, list) and len(o) == 3 and isinstance(o[0], int) and not isinstance(o[0], bool)
             and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in o[1:]) and o[1] <= o[2]
             for o in value)
    return None if ok else 'must be a list of [camera index, start s, end s]'


def probability(value):
    return None if 0 <= value <= 1 else 'must be a probability, 0 … 1'


def camera_out(outages, camera_index, sim_seconds):
    """Whether camera `camera_index` is switched off at `sim_seconds` after the start."""
    return any(index == camera_index and start <= sim_seconds < end for index, start, end in outages)


SIM_PARAMS = (
    Param('scenario', 'robots', str, 'what is filmed: ' + ' | '.join(SCENARIOS), one_of(*SCENARIOS)),
    Param('robot_count', 20, int, 'number of e-pucks (robots and static scenarios)', non_negative),
    Param('robot_ids', [], list, 'tag IDs of the e-pucks; [] means 0 … robot_count − 1', _ids),
    Param('seed', 0, int, 'seed of every random choice (placement, motion, noise)', non_negative),
    Param('rate', 15.0, float, 'frames per second of simulated time', positive),
    Param('real_time_factor', 1.0, float, 'simulated seconds per wall-clock second (< 1: slower than '
          'real time; stamps follow /clock only with use_sim_time)', positive),
    Param('camera_output', 'raw', str, 'raw: each camera sends its driver\'s bayer_rggb8 camera/image_raw, '
          'distorted by its lens (image_proc rectifies it); rectified: bgr8 camera/image_rect_color drawn '
          'directly, as image_proc would make it (cheaper)', one_of(*CAMERA_OUTPUTS)),
    Param('realism', 'default', str, 'image effects preset: ' + ' | '.join(PRESETS), one_of(*PRESETS)),
    Param('defocus_sigma', -1.0, float, 'override of the preset: Gaussian defocus, px (< 0: preset)'),
    Param('exposure', -1.0, float, 'override of the preset: exposure time for motion blur, s (< 0: preset)'),
    Param('noise_sigma', -1.0, float, 'override of the preset: sensor noise, grey levels (< 0: preset)'),
    Param('light_falloff', -1.0, float, 'override of the preset: darkening towards the corners (< 0: preset)'),
    Param('tiled_floor', 'preset', str, 'override of the preset: true | false | preset',
          one_of('true', 'false', 'preset')),
    Param('resolution', [], list, '[width, height] of the images; [] for the calibrated 1620 × 1220',
          _resolution),
    Param('arena_origin', list(DEFAULT_BOARD_POSE), list, 'pose [x, y, yaw] in the world of the calibration '
          'board, i.e. of the arena frame in which ground truth is given', _pose),
    Param('arena', '', str, 'arena description YAML (docs/arena.md): the cameras, each placed by its sim block; '
          'empty: tycho_launchers/config/arena.yaml'),
    Param('checkerboard_camera', '', str, 'scenario checkerboard: the camera whose view the board tours '
          '(e.g. camera_0); empty: every camera\'s in turn'),
    Param('camera_info_dir', '', str, 'where the cameras keep their calibrations, as camera drivers do: each '
          'publishes DIR/camera_<i>_calibration.yaml (uncalibrated while there is none) and stores there what '
          'camera/set_camera_info gives it (camera_calibration\'s COMMIT); empty: each publishes its lens as '
          'it is and refuses set_camera_info'),
    Param('wrong_id_rate', 0.0, float, 'probability per camera and frame that one robot that camera sees '
          'wears another ID\'s tag in that image (misreads on purpose)', probability),
    Param('far_jump_rate', 0.0, float, 'probability per camera and frame that a robot\'s tag is drawn once more '
          'elsewhere in that camera\'s view (misreads on purpose)', probability),
    Param('camera_outages', [], list, 'cameras switched off: [[camera index, start s, end s], ...] in '
          'simulated seconds since the start; an off camera publishes nothing', _outages),
    Param('camera_bumps', [], list, 'cameras moved during the run: [[camera index, start s, dx, dy, dz, dyaw, '
          'dtilt_x, dtilt_y, ramp s], ...]: from start (simulated s) on, the camera\'s layout pose is off by '
          'that much (m, rad), at once (ramp 0) or steadily over ramp s (a sagging mount)', bumps_problem),
)


def realism_from(values):
    preset = PRESETS[values['realism']]
    changes = {name: values[name] for name in ('defocus_sigma', 'exposure', 'noise_sigma', 'light_falloff')
               if values[name] >= 0}
    if values['tiled_floor'] != 'preset':
        changes['tiled_floor'] = values['tiled_floor'] == 'true'
    return preset._replace(**changes)


def arena_from(values):
    """The Arena described by validated SIM_PARAMS values."""
    ids = values['robot_ids'] or list(range(values['robot_count']))
    return Arena(scenario=values['scenario'], robot_ids=ids, seed=values['seed'],
                 realism=realism_from(values), arena_file=values['arena'] or None,
                 resolution=tuple(values['resolution']) or None,
                 arena_origin=tuple(values['arena_origin']), camera_output=values['camera_output'],
                 checkerboard_camera=values['checkerboard_camera'],
                 bumps=bumps_from_values(values['camera_bumps']))
