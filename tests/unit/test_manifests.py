"""Each package's manifest declares the ROS packages its Python code imports (libraries and nodes), and
nothing of Tycho's that it does not use: catkin_lint checks the build, not Python imports."""
import ast
import os
import xml.etree.ElementTree as ElementTree

import pytest
import rospkg

WORKSPACE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SOURCES = os.path.join(WORKSPACE, 'src')
PACKAGES = sorted(p for p in os.listdir(SOURCES) if os.path.isfile(os.path.join(SOURCES, p, 'package.xml')))
#: Python modules of ROS packages whose module name is not the package's.
MODULE_PACKAGES = {'rosbag': 'rosbag', 'genpy': 'genpy', 'roslib': 'roslib', 'rosgraph': 'rosgraph',
                   'rospkg': 'rospkg', 'rosnode': 'rosnode', 'diagnostic_updater': 'diagnostic_updater'}


def python_files(package):
    root = os.path.join(SOURCES, package)
    for directory, _, files in os.walk(root):
        for name in files:
            path = os.path.join(directory, name)
            if name.endswith('.py') and name != 'setup.py':
                yield path
            elif os.path.basename(directory) in ('nodes', 'scripts'):
                with open(path, errors='replace') as stream:
                    if 'python' in stream.readline():
                        yield path


def imported_modules(path):
    with open(path) as stream:
        tree = ast.parse(stream.read(), path)
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name.split('.')[0]
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            yield node.module.split('.')[0]


def ros_packages_of(modules):
    known = set(rospkg.RosPack().list()) | set(PACKAGES)
    return {MODULE_PACKAGES.get(m, m) for m in modules if MODULE_PACKAGES.get(m, m) in known}


def exec_depends(package):
    tree = ElementTree.parse(os.path.join(SOURCES, package, 'package.xml'))
    return {e.text.strip() for e in tree.getroot() if e.tag in ('exec_depend', 'depend')}


@pytest.mark.parametrize('package', [p for p in PACKAGES if p not in ('tycho_launchers', 'tycho_msgs')])
def test_manifest_declares_what_the_code_imports(package):
    used = ros_packages_of(m for path in python_files(package) for m in imported_modules(path)) - {package}
    declared = exec_depends(package)
    assert not used - declared, '%s imports %s without declaring it' % (package, sorted(used - declared))
    unused = {p for p in declared - used if p.startswith('tycho_')}
    assert not unused, '%s declares %s but does not import it' % (package, sorted(unused))
