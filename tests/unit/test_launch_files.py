"""The launch tree as roslaunch reads it (no ROS master, no robot_localization needed)."""
import os

import pytest
import yaml

from launch_tree import LAUNCHERS, load_tree


def load(launch_file, **args):
    return load_tree(launch_file, ['%s:=%s' % kv for kv in args.items()])


def ukf_keys(name='ukf_tycho.yaml'):
    with open(os.path.join(LAUNCHERS, 'config', name)) as stream:
        return yaml.safe_load(stream)


def robot_localization_params(config, j):
    prefix = '/epuck_%d/ukf_se/' % j
    return {k[len(prefix):]: p.value for k, p in config.params.items() if k.startswith(prefix)}


CAMERA_TOPICS = ('odom0', 'odom1', 'odom2')


@pytest.mark.parametrize('name', ['ukf_tycho_absolute.yaml', 'ukf_tycho.yaml'])
def test_fifty_robot_localization_nodes_with_their_parameters_and_inputs(name):
    args = {} if name == 'ukf_tycho_absolute.yaml' else {'ukf_config': os.path.join(LAUNCHERS, 'config', name)}
    config = load('multi_camera.launch', camera='sim', **args)    # the default: ukf_tycho_absolute.yaml
    ukf = [n for n in config.nodes if n.type == 'ukf_localization_node']
    assert len(ukf) == 50
    expected = ukf_keys(name)
    for j in range(50):
        (node,) = [n for n in ukf if n.namespace == '/epuck_%d/' % j]
        assert (node.package, node.name) == ('robot_localization', 'ukf_se')
        params = robot_localization_params(config, j)
        assert params.pop('base_link_frame') == 'base_link_%d' % j
        assert [params.pop(k) for k in CAMERA_TOPICS] == ['/camera_%d/epuck_%d/odom' % (i, j) for i in range(3)]
        assert params == {k: v for k, v in expected.items() if k != 'base_link_frame' and k not in CAMERA_TOPICS}
        assert '/epuck_%d/ukf_se/' % j in config.clear_params


def test_ukf_yaml_has_every_key_of_the_original():
    keys = ukf_keys()
    assert keys['frequency'] == 30 and keys['two_d_mode'] is True
    assert [keys['odom%d_differential' % i] for i in range(3)] == [True, True, False]
    for i in range(3):
        assert keys['odom%d' % i] == 'camera_%d/odom' % i
        assert keys['odom%d_config' % i] == [True, True, False, False, False, True] + [False] * 9
    assert len(keys['process_noise_covariance']) == 225 and keys['process_noise_covariance'][0] == 0.05
    assert all(isinstance(v, float) for v in keys['initial_estimate_covariance'])
    assert keys['initial_estimate_covariance'][16] == pytest.approx(1e-9)
    assert (keys['alpha'], keys['kappa'], keys['beta']) == (0.001, 0, 2)
    assert keys['acceleration_limits'] == [1.3, 0.0, 0.0, 0.0, 0.0, 3.4]


def test_the_default_robot_localization_configuration_changes_what_its_comments_explain_and_nothing_else():
    config = load('multi_camera.launch', camera='sim', first_tag=4, last_tag=4)
    params, original = robot_localization_params(config, 4), ukf_keys()
    changed = {k: v for k, v in params.items()
               if original.get(k) != v and k != 'base_link_frame' and k not in CAMERA_TOPICS}
    assert changed == {
        # Every camera absolute: no dead reckoning from differences when camera 2 is lost (yaw flip, NaN).
        'odom0_differential': False, 'odom1_differential': False,
        # Mahalanobis gates (none by default): a pose ~16 cm off the prediction is rejected.
        'odom0_pose_rejection_threshold': 5.0, 'odom1_pose_rejection_threshold': 5.0,
        'odom2_pose_rejection_threshold': 5.0,
        # A queue of more than one image per camera topic.
        'odom0_queue_size': 5, 'odom1_queue_size': 5, 'odom2_queue_size': 5,
        # No jump to "now" between late images (the lag regime).
        'sensor_timeout': 0.25}
    assert not set(original) - set(params)
    text = open(os.path.join(LAUNCHERS, 'config', 'ukf_tycho_absolute.yaml')).read()
    assert text.count('# CHANGED') == 4
    for reason in ('the yaw flip', 'pose trails the truth by the latency', 'Mahalanobis', 'drops'):
        assert reason in text


def test_builtin_fusion_replaces_them_with_one_node():
    config = load('multi_camera.launch', camera='sim', fusion='builtin', first_tag=0, last_tag=19)
    assert not [n for n in config.nodes if n.type == 'ukf_localization_node']
    (fusion,) = [n for n in config.nodes if n.package == 'tycho_fusion']
    assert config.params['/fusion/tags'].value == list(range(20))
    assert config.params['/fusion/odom2_differential'].value is False


def test_tag_range_and_camera_pipelines():
    config = load('multi_camera.launch', camera='sim', first_tag=3, last_tag=7)
    assert sorted(n.namespace for n in config.nodes if n.type == 'ukf_localization_node') == \
        ['/epuck_%d/' % j for j in range(3, 8)]
    names = {n.namespace + n.name for n in config.nodes}
    for i in range(3):
        assert {'/camera_%d/tracker' % i, '/camera_%d/transformer' % i} <= names
        assert config.params['/camera_%d/transformer/calibration_file' % i].value.endswith(
            'tycho_sim/calibration/camera_%d_transformer.yaml' % i)
    real = load('multi_camera.launch', camera='vimba', fusion='none')
    assert {'/camera_%d/camera' % i for i in range(3)} <= {n.namespace + n.name for n in real.nodes}
    assert real.params['/camera_0/transformer/calibration_file'].value.endswith(
        'tycho_transformer/config/camera_0_transformer.yaml')


def test_transformer_calibration_launch():
    config = load('transformer_calibration.launch', camera='sim', calibration_dir='/tmp/x')
    supervisor = [n for n in config.nodes if n.name == 'supervisor']
    assert supervisor[0].required and supervisor[0].package == 'tycho_transformer'
    for i in range(3):
        assert config.params['/camera_%d/calibrator/output_file' % i].value == '/tmp/x/camera_%d_transformer.yaml' % i
    assert config.params['/sim_arena/scenario'].value == 'calibration_board'


def test_crop_masks_in_the_tracker_and_serves_image_cropped():
    config = load('multi_camera.launch', camera='sim', fusion='none', crop='true', crop_dir='/tmp/c')
    for i in range(3):
        path = '/tmp/c/camera_%d_cropper.yaml' % i
        assert config.params['/camera_%d/tracker/crop' % i].value is True
        assert config.params['/camera_%d/tracker/crop_file' % i].value == path
        assert config.params['/camera_%d/cropper/polygon_file' % i].value == path
    real = load('multi_camera.launch', camera='vimba', fusion='none', crop='true')
    assert real.params['/camera_1/cropper/polygon_file'].value.endswith('tycho_cropper/config/camera_1_cropper.yaml')
    uncropped = load('multi_camera.launch', camera='sim', fusion='none')
    assert not [n for n in uncropped.nodes if n.package == 'tycho_cropper']
    assert '/camera_0/tracker/crop_file' not in uncropped.params


def test_cropper_calibration_launch():
    config = load('cropper_calibration.launch', camera='sim', crop_dir='/tmp/c', ratio=0.5)
    (supervisor,) = [n for n in config.nodes if n.name == 'supervisor']
    assert supervisor.required and supervisor.package == 'tycho_cropper'
    for i in range(3):
        assert config.params['/camera_%d/calibrator/output_file' % i].value == '/tmp/c/camera_%d_cropper.yaml' % i
        assert config.params['/camera_%d/calibrator/ratio' % i].value == 0.5
        assert config.params['/camera_%d/calibrator/index' % i].value == i
    assert load('cropper_calibration.launch', camera='sim').params['/camera_0/calibrator/output_file'].value.endswith(
        'tycho_sim/calibration/camera_0_cropper.yaml')
    real = load('cropper_calibration.launch')
    assert real.params['/camera_2/calibrator/ratio'].value == 0.8
    assert {'/camera_%d/camera' % i for i in range(3)} <= {n.namespace + n.name for n in real.nodes}


def test_aruco_record_launch():
    config = load('aruco_record.launch', duration=12, output_dir='/tmp/a', prefix='sheet')
    (recorder,) = config.nodes
    assert (recorder.package, recorder.type, recorder.required) == ('tycho_recorder', 'recorder_node', True)
    assert config.params['/aruco_recorder/duration'].value == 12
    assert config.params['/aruco_recorder/output_dir'].value == '/tmp/a'
    assert config.params['/aruco_recorder/video_topics'].value == []
    assert '/aruco_recorder/state' in config.params['/aruco_recorder/summary_topics'].value


def test_the_trackers_search():
    assert load('multi_camera.launch', camera='sim', fusion='none').params['/camera_1/tracker/search'].value == 'regions'
    full = load('multi_camera.launch', camera='sim', fusion='none', search='full')
    assert all(full.params['/camera_%d/tracker/search' % i].value == 'full' for i in range(3))


def test_any_arena_description_and_a_host_of_its_own():
    five = os.path.join(LAUNCHERS, 'config', 'arena_5.yaml')
    names = ['centre', 'north_east', 'north_west', 'south_west', 'south_east']
    config = load('multi_camera.launch', camera='sim', arena=five, first_tag=0, last_tag=1)
    for name in names:
        assert config.params['/%s/transformer/calibration_file' % name].value.endswith('/%s_transformer.yaml' % name)
    params = robot_localization_params(config, 1)
    assert [params['odom%d' % k] for k in range(5)] == ['/%s/epuck_1/odom' % n for n in names]
    assert 'odom5' not in params
    # Every key of the configuration, for each of the five cameras.
    expected = ukf_keys('ukf_tycho_absolute.yaml')
    for k in range(5):
        for key in [key for key in expected if key.startswith('odom0_')]:
            assert params['odom%d_%s' % (k, key[len('odom0_'):])] == expected[key]
    assert set(params) == set(expected) | {'odom%d%s' % (k, suffix) for k in (3, 4)
                                                                for suffix in ('', '_config', '_differential',
                                                                               '_pose_rejection_threshold',
                                                                               '_queue_size')}
    assert config.params['/sim_arena/arena'].value == five
    builtin = load('multi_camera.launch', camera='sim', arena=five, fusion='builtin')
    assert builtin.params['/fusion/arena'].value == five
    # A second host runs only the pipelines it is given, with no simulator, fusion or markers of its own.
    host = load('multi_camera.launch', camera='sim', arena=five, cameras='north_east,south_west', only_cameras='true')
    assert {n.namespace.strip('/') for n in host.nodes if n.name == 'tracker'} == {'north_east', 'south_west'}
    assert {(n.package, n.type) for n in host.nodes if n.namespace == '/'} == {('tycho_launchers', 'cameras')}
    assert [n.name for n in host.nodes if n.type == 'cameras'] == ['cameras_north_east_south_west']
    assert not [n for n in host.nodes if n.type == 'ukf_localization_node']
