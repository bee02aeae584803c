"""Every node answers --help with its parameters, and every parameter it declares is in its package's
README: the two are kept in step."""
import os
import re
import subprocess
import sys

import pytest

WORKSPACE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SOURCES = os.path.join(WORKSPACE, 'src')
NODES = sorted((package, os.path.join(directory, name))
               for package in os.listdir(SOURCES)
               for directory in (os.path.join(SOURCES, package, 'nodes'), os.path.join(SOURCES, package, 'scripts'))
               if os.path.isdir(directory)
               for name in os.listdir(directory))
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
    if os.path.basename(node) == 'aruco_analysis.py':
        pytest.skip('a command-line tool: its options are argparse\'s (--help), not parameters')
    parameters = declared_parameters(node)
    assert parameters is not None, '%s --help lists no parameters' % node
    with open(os.path.join(SOURCES, package, 'README.md')) as stream:
        readme = stream.read()
    missing = [p for p in parameters if p != DETECTOR_FIELDS and '`~%s`' % p not in readme]
    assert not missing, '%s README lacks %s' % (package, ', '.join('~' + p for p in missing))
