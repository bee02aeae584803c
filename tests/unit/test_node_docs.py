"""Every node answers --help with its parameters, every parameter it declares is in its package's
README, and the launch files set no parameter a node does not read: the three are kept in step."""
import os
import re
import subprocess
import sys

import pytest
import yaml

WORKSPACE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SOURCES = os.path.join(WORKSPACE, 'src')
NODES = sorted((package, os.path.join(directory, name))
               for package in os.listdir(SOURCES)
               for directory in (os.path.join(SOURCES, package, 'nodes'), os.path.join(SOURCES, package, 'scripts'))
               if os.path.isdir(directory)
               for name in os.listdir(directory))
#: Programs that are not nodes: their options are argparse's.
COMMAND_LINE_TOOLS = {'aruco_analysis.py', 'export'}
#: Parameters the nodes read that are documented under another name than their own.
DETECTOR_FIELDS = '<DetectorParameters field>'


def declared_parameters(node):
    out = subprocess.run([sys.executable, node, '--help'], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                         universal_newlines=True, timeout=60)
    assert out.returncode == 0, '%s --help failed: %s' % (node, out.stdout[-500:])
    if 'Parameters:' not in out.stdout:
        return None
    return re.findall(r'^  ~(\S+) \(', out.stdout.split('Parameters:', 1)[1], re.MULTILINE)


@pytest.mark.parametrize('package, node', NODES, ids=[os.path.basename(n) + '@' + p for p, n in NODES])
def test_every_declared_parameter_is_in_the_readme(package, node):
    if os.path.basename(node) in COMMAND_LINE_TOOLS:
        pytest.skip('a command-line tool: its options are argparse\'s (--help), not parameters')
    parameters = declared_parameters(node)
    assert parameters is not None, '%s --help lists no parameters' % node
    with open(os.path.join(SOURCES, package, 'README.md')) as stream:
        readme = stream.read()
    missing = [p for p in parameters if p != DETECTOR_FIELDS and '`~%s`' % p not in readme]
    assert not missing, '%s README lacks %s' % (package, ', '.join('~' + p for p in missing))


#: Launch configurations covering every node of ours the launch tree starts, and every way it sets them.
LAUNCH_CONFIGURATIONS = [
    ('multi_camera.launch', ['camera:=sim', 'fusion:=builtin', 'crop:=true', 'record:=true', 'video_dir:=/tmp/v']),
    ('multi_camera.launch', ['camera:=video', 'videos:=a.mkv,b.mkv,c.mkv']),
    ('multi_camera.launch', ['camera:=vimba']),
    ('transformer_calibration.launch', ['camera:=sim']),
    ('cropper_calibration.launch', ['camera:=sim']),
    ('aruco_record.launch', []),
    ('recalibration.launch', ['camera:=camera_1']),
    ('reprocess.launch', ['bag:=/tmp/x.bag', 'id_confirmation:=false', 'video_bag:=/tmp/v.bag']),
    ('sim_arena.launch', ['scenario:=checkerboard', 'checkerboard_camera:=camera_0', 'camera_info_dir:=/tmp/c']),
]


def node_script(package, node_type):
    for directory in ('nodes', 'scripts'):
        path = os.path.join(SOURCES, package, directory, node_type)
        if os.path.isfile(path):
            return path
    return None


def declared(package, node_type, cache={}):
    if (package, node_type) not in cache:
        cache[package, node_type] = declared_parameters(node_script(package, node_type))
    return cache[package, node_type]


def config_keys(*names):
    keys = set()
    for name in names:
        with open(os.path.join(SOURCES, 'tycho_launchers', 'config', name)) as stream:
            keys |= set(yaml.safe_load(stream))
    return keys


def test_the_launch_files_set_only_parameters_their_nodes_read():
    from launch_tree import load_tree
    # Files shared with another reader: the ArUco detector's fields, robot_localization's configuration.
    shared = {'tracker': config_keys('tracker_detector.yaml'),
              'fusion': config_keys('ukf_tycho.yaml', 'ukf_tycho_absolute.yaml')}
    unknown, seen = [], set()
    for launch_file, argv in LAUNCH_CONFIGURATIONS:
        config = load_tree(launch_file, argv)
        for node in config.nodes:
            if node_script(node.package, node.type) is None:
                continue
            seen.add((node.package, node.type))
            prefix = node.namespace + node.name + '/'
            allowed = set(declared(node.package, node.type)) | shared.get(node.type, set())
            unknown += ['%s: %s (%s/%s)' % (launch_file, key, node.package, node.type)
                        for key in config.params if key.startswith(prefix)
                        and key[len(prefix):].split('/')[0] not in allowed]
    assert not unknown, 'parameters no node reads:\n' + '\n'.join(unknown)
    assert len(seen) >= 10, seen
