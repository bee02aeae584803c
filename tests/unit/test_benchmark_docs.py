"""The README's table of benchmarks lists every benchmark script, and no script that is not there."""
import os
import re

WORKSPACE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BENCHMARKS = os.path.join(WORKSPACE, 'tests', 'benchmarks')


def scripts():
    """The benchmarks' scripts: the files of tests/benchmarks that run as a program (not its helpers)."""
    found = set()
    for name in os.listdir(BENCHMARKS):
        if name.endswith('.py'):
            with open(os.path.join(BENCHMARKS, name)) as stream:
                if "if __name__ == '__main__':" in stream.read():
                    found.add('tests/benchmarks/' + name)
    return found


def test_the_readme_lists_every_benchmark():
    with open(os.path.join(WORKSPACE, 'README.md')) as stream:
        listed = set(re.findall(r'^\| `(tests/benchmarks/[\w.]+)` \|', stream.read(), re.MULTILINE))
    found = scripts()
    assert found, 'no benchmark found in %s' % BENCHMARKS
    assert not found - listed, 'the README\'s benchmark table lacks %s' % sorted(found - listed)
    assert not listed - found, 'the README lists benchmarks that are not there: %s' % sorted(listed - found)
