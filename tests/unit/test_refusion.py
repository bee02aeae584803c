"""tycho_recorder.refusion's pieces without a master: the fusion's launch, the topics it reads and
publishes, and the bag played into it (the played re-fusion itself: tests/integration/test_reprocess.py)."""
import os
import xml.etree.ElementTree as ElementTree

import pytest
import yaml

from test_reprocessing import CAMERAS, ROBOTS, settings
from tycho_common.params import read_params
from tycho_fusion.config import FUSION_PARAMS
from tycho_recorder import refusion
from tycho_recorder.reprocess import ReprocessError, reprocess
from tycho_sim.summary_bag import write_summary_bag
from tycho_transformer.transformer import TRANSFORMER_PARAMS


@pytest.fixture(scope='module')
def recorded(tmp_path_factory):
    bag = str(tmp_path_factory.mktemp('refusion') / 'experiment-summary.bag')
    return bag, write_summary_bag(bag, 4.0, robots=ROBOTS)


def test_the_builtin_fusion_alone_on_simulated_time_with_one_input_per_camera():
    root = ElementTree.fromstring(refusion.fusion_launch_xml('builtin', settings(), CAMERAS, range(3)))
    assert [(p.get('name'), p.get('value')) for p in root.findall('param')] == [('/use_sim_time', 'true')]
    (node,) = root.findall('node')
    assert (node.get('pkg'), node.get('type'), node.get('required')) == ('tycho_fusion', 'fusion', 'true')
    params = yaml.safe_load(node.find('rosparam').text)
    assert params['tags'] == [0, 1, 2] and [params['odom%d' % k] for k in range(3)] == [n + '/odom' for n in CAMERAS]
    assert 'odom3' not in params and params['frequency'] == settings()['frequency']


def test_robot_localization_one_filter_per_tag_reading_every_camera():
    root = ElementTree.fromstring(refusion.fusion_launch_xml('robot_localization', settings(), CAMERAS[:2], [4, 7]))
    nodes = root.findall('node')
    assert [(n.get('ns'), n.get('type')) for n in nodes] == [('epuck_4', 'ukf_localization_node'),
                                                           ('epuck_7', 'ukf_localization_node')]
    params = yaml.safe_load(nodes[1].find('rosparam').text)
    assert (params['odom0'], params['odom1'], params['base_link_frame']) == ('/camera_0/epuck_7/odom',
                                                                             '/camera_1/epuck_7/odom', 'base_link_7')


def test_what_each_fusion_reads_and_publishes():
    reads, publishes = refusion.fusion_topics('builtin', CAMERAS[:2], [0, 5])
    assert reads == ['/camera_0/tag_poses', '/camera_1/tag_poses', '/camera_0/view', '/camera_1/view']
    assert publishes == ['/epuck_0/odometry/filtered', '/epuck_5/odometry/filtered', '/fusion/ticks']
    reads, publishes = refusion.fusion_topics('robot_localization', CAMERAS[:2], [0, 5])
    assert reads == ['/camera_0/epuck_0/odom', '/camera_0/epuck_5/odom', '/camera_1/epuck_0/odom', '/camera_1/epuck_5/odom']
    assert publishes == ['/epuck_0/odometry/filtered', '/epuck_5/odometry/filtered']


def transformed_cameras(bag):
    """The Transformed cameras of `bag`, as re-processing makes them."""
    from tycho_recorder.reprocess import _read_and_transform
    params = read_params(TRANSFORMER_PARAMS, lambda name, default: {'yaw_estimate': 'square_fit'}.get(name, default))
    return [_read_and_transform(bag, name, '', params, [], None) for name in CAMERAS]


def test_the_played_bag_holds_what_the_fusion_reads_and_the_end_after_the_last_frame(recorded, tmp_path):
    import rosbag
    bag, truth = recorded
    transformed = transformed_cameras(bag)
    builtin = refusion.played_inputs('builtin', transformed, range(ROBOTS))
    path = str(tmp_path / 'played.bag')
    end = refusion.write_input_bag(path, builtin)
    assert end == pytest.approx(builtin[-1][0] + refusion.END_AFTER)
    with rosbag.Bag(path) as played:
        info = played.get_type_and_topic_info().topics
        assert set(info) == {'/%s/%s' % (n, t) for n in CAMERAS for t in ('tag_poses', 'view')} | {refusion.END_TOPIC}
        assert [info['/camera_0/tag_poses'].message_count] == [sum(len(d.counts) for d in transformed[:1])]
        headers = [h for topic, _, _, h in played.read_messages(return_connection_header=True) if topic.endswith('/view')]
        assert headers and all(h['latching'] in ('1', b'1') for h in headers)           # a fusion started late has them
        times = [t.to_sec() for _, _, t in played.read_messages()]
        assert times == sorted(times) and times[-1] == pytest.approx(end)
    # robot_localization: each camera's per-tag odometry, only of the tags fused.
    from nav_msgs.msg import Odometry
    from tycho_recorder.reprocess import pose_messages
    odometry = refusion.played_inputs('robot_localization', transformed, [1, 2])
    every = [item[1] for done in transformed for item in pose_messages(done, Odometry)]
    fused = {'/%s/epuck_%d/odom' % (n, j) for n in CAMERAS for j in (1, 2)}
    assert [topic for _, topic, _, _ in odometry] != [] and sorted(t for _, t, _, _ in odometry) == sorted(
        t for t in every if t in fused)
    assert refusion.write_input_bag(str(tmp_path / 'nothing.bag'), []) is None


def test_a_fusion_not_installed_is_refused_naming_the_fix():
    import rospkg
    try:
        rospkg.RosPack().get_path('robot_localization')
    except rospkg.ResourceNotFound:
        with pytest.raises(ReprocessError, match='robot_localization is not installed.*fusion:=builtin'):
            refusion.require_fusion('robot_localization')
    else:
        refusion.require_fusion('robot_localization')
    refusion.require_fusion('builtin')


def test_reprocess_refuses_an_unknown_fusion(recorded, tmp_path):
    bag, _ = recorded
    with pytest.raises(ReprocessError, match='fusion ekf: must be one of builtin, robot_localization'):
        reprocess(bag, CAMERAS, read_params(TRANSFORMER_PARAMS, lambda n, d: d), settings(),
                  read_params(FUSION_PARAMS, lambda n, d: d), output=str(tmp_path / 'x.bag'), fusion='ekf')
    assert not os.path.exists(str(tmp_path / 'x.bag'))
