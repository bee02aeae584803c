"""The workspace's setup script gives every node one BLAS thread, unless the user chose otherwise."""
import os
import subprocess

WORKSPACE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
VARIABLES = ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS')


def sourced(preset):
    """The three variables after `source devel/setup.bash` in an environment holding only `preset`."""
    script = 'source "%s/devel/setup.bash" && %s' % (WORKSPACE, ' && '.join('echo "${%s-}"' % v for v in VARIABLES))
    env = dict(preset, PATH=os.environ['PATH'], HOME=os.environ.get('HOME', '/tmp'))
    return subprocess.run(['bash', '-c', script], env=env, capture_output=True, text=True,
                          check=True).stdout.split('\n')[:3]


def test_the_setup_script_sets_one_blas_thread_and_keeps_a_value_the_user_set():
    assert sourced({}) == ['1', '1', '1']
    assert sourced({'OPENBLAS_NUM_THREADS': '4'}) == ['4', '1', '1']
