"""The launch tree as roslaunch reads it (no ROS master), with the camera pipelines that the cameras
node generates from the arena description expanded into it."""
import os
import tempfile

import roslaunch.config
import rospkg

from tycho_launchers.pipelines import pipelines_xml_of

LAUNCHERS = rospkg.RosPack().get_path('tycho_launchers')


def load_tree(launch_file, argv=()):
    """roslaunch's config of `launch_file` (in tycho_launchers/launch) with `argv` ['name:=value'],
    and of every camera pipeline its cameras node would start."""
    files = [(os.path.join(LAUNCHERS, 'launch', launch_file), list(argv))]
    config = roslaunch.config.load_config_default(files, None, verbose=False)
    nodes = [n.namespace + n.name + '/' for n in config.nodes if (n.package, n.type) == ('tycho_launchers', 'cameras')]
    params = {}
    for key, param in config.params.items():
        if nodes and key.startswith(nodes[0]):
            *path, name = key[len(nodes[0]):].split('/')
            table = params
            for part in path:
                table = table.setdefault(part, {})
            table[name] = param.value
    if not params:
        return config
    _, xml = pipelines_xml_of(params, os.path.join(LAUNCHERS, 'launch'),
                              os.path.join(tempfile.gettempdir(), 'tycho-launch-tree.rviz'))
    return roslaunch.config.load_config_default(files, None, roslaunch_strs=[xml], verbose=False)
