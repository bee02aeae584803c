"""Starting and stopping ROS processes: a private roscore on a free port, and launch files run in their
own process groups, stopped with everything they started (tests, benchmarks, make demo)."""
import os
import signal
import socket
import subprocess
import time


def free_port():
    with socket.socket() as sock:
        sock.bind(('127.0.0.1', 0))
        return sock.getsockname()[1]


def stop_group(process, timeout=15.0):
    """SIGINT (roslaunch's clean shutdown), then SIGTERM, then SIGKILL, to the process group."""
    for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
        if process.poll() is not None:
            break
        try:
            os.killpg(process.pid, sig)
        except ProcessLookupError:
            break
        try:
            process.wait(wait)
        except subprocess.TimeoutExpired:
            continue
    # Children that outlived their parent (same group) are killed too.
    try:
        os.killpg(process.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def start_roscore(ros_home, point_here=True):
    """(process, env) of a new roscore on a free port using `ros_home`; with `point_here`, this
    process's environment is pointed at it too."""
    port = free_port()
    env = dict(os.environ, ROS_MASTER_URI='http://127.0.0.1:%d' % port, ROS_HOME=ros_home,
               ROS_LOG_DIR=os.path.join(ros_home, 'log'), ROS_IP='127.0.0.1')
    env.pop('ROS_HOSTNAME', None)
    log = open(os.path.join(ros_home, 'roscore.log'), 'w')
    process = subprocess.Popen(['roscore', '-p', str(port)], env=env, stdout=log, stderr=subprocess.STDOUT,
                               start_new_session=True)
    log.close()
    if point_here:
        os.environ.update({k: env[k] for k in ('ROS_MASTER_URI', 'ROS_HOME', 'ROS_LOG_DIR', 'ROS_IP')})
        os.environ.pop('ROS_HOSTNAME', None)
    import rosgraph
    deadline = time.time() + 30
    while not rosgraph.is_master_online(env['ROS_MASTER_URI']):
        if time.time() > deadline or process.poll() is not None:
            stop_group(process)
            raise RuntimeError('roscore did not start; see %s/roscore.log' % ros_home)
        time.sleep(0.2)
    return process, env


class Launches(object):
    def __init__(self, env, log_dir):
        self.env, self.log_dir, self.processes = env, log_dir, []

    def start(self, package, launch_file, extra_env=None, **args):
        """Starts `roslaunch package launch_file name:=value …` (package None: launch_file is a
        path), its environment updated with `extra_env` (a value None removes the variable); returns
        the Popen, with `log_path` (its output)."""
        target = [package, launch_file] if package else [launch_file]
        command = ['roslaunch', '--wait'] + target + ['%s:=%s' % kv for kv in args.items()]
        log = open(os.path.join(self.log_dir, '%s-%d-%d.log' % (os.path.basename(launch_file), len(self.processes),
                                                               int(time.time() * 1000))), 'w')
        env = dict(self.env, **(extra_env or {}))
        env = {name: value for name, value in env.items() if value is not None}
        process = subprocess.Popen(command, env=env, stdout=log, stderr=subprocess.STDOUT,
                                   start_new_session=True)
        process.log_path = log.name
        self.processes.append((process, log))
        return process

    def stop_all(self):
        for process, log in reversed(self.processes):
            stop_group(process)
            log.close()
        self.processes = []
