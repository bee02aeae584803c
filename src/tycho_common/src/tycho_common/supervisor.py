"""Calibration supervisor, shared by the transformer and the cropper calibrations.

Each camera's calibrator publishes `/<camera>/alive` (std_msgs/Bool): true while it works, false once
done. The supervisor ends (and, being a required node, ends the whole launch) when every camera is
finished: its last `alive` was false, or its calibrator has exited (a lost final message, a crash),
or after a timeout. A calibrator that exits unregisters; one still registered is taken for gone only
after it has left SILENT_ROUNDS pings in a row unanswered (a crash leaves its registration behind,
and a busy machine may leave one ping unanswered).
"""
import time

WAITING, RUNNING, DONE, EXITED = 'waiting', 'running', 'done', 'exited'
SILENT_ROUNDS = 3


class CalibrationWatch(object):
    """What the supervisor knows of each camera's calibrator."""

    def __init__(self, cameras):
        self.state = {camera: WAITING for camera in cameras}
        self.silent = {camera: 0 for camera in cameras}         # pings unanswered in a row

    def on_alive(self, camera, alive):
        if self.state[camera] in (WAITING, RUNNING):
            self.state[camera] = RUNNING if alive else DONE

    def on_presence(self, camera, registered, answering=True):
        """`registered`: whether a node publishes the camera's alive topic at the master; `answering`:
        whether that node answered a ping."""
        if self.state[camera] == WAITING and registered and answering:
            self.state[camera] = RUNNING
        elif self.state[camera] == RUNNING:
            self.silent[camera] = 0 if registered and answering else self.silent[camera] + 1
            if not registered or self.silent[camera] >= SILENT_ROUNDS:
                self.state[camera] = EXITED

    @property
    def finished(self):
        return all(state in (DONE, EXITED) for state in self.state.values())

    def summary(self):
        return ', '.join('%s %s' % item for item in sorted(self.state.items()))


def run_supervisor(label):
    """The supervisor node: `label` names the calibration in its log lines."""
    import sys

    import rosgraph
    import rosnode
    import rospy
    from std_msgs.msg import Bool

    from tycho_common.arena import ARENA_PARAMS, cameras_of_params
    from tycho_common.params import Param, non_negative, print_help_if_asked, read_node_params

    params_spec = (
        Param('timeout', 600.0, float, 'give up after this many seconds (0: never)', non_negative),
    ) + ARENA_PARAMS
    print_help_if_asked(sys.argv, SUPERVISOR_DOC % label, params_spec)
    rospy.init_node('supervisor')
    params = read_node_params(params_spec, rospy.get_param, rospy.logfatal)
    cameras = cameras_of_params(params, rospy.logfatal, label)
    watch = CalibrationWatch(cameras)
    for camera in cameras:
        rospy.Subscriber('/%s/alive' % camera, Bool,
                         lambda msg, cam=camera: watch.on_alive(cam, msg.data), queue_size=10)
    master = rosgraph.Master(rospy.get_name())
    start = time.monotonic()
    def presence():
        """{camera: (registered, answering)}, or None when the master did not answer (a busy machine:
        rosnode's ping times out the master's lookup too)."""
        try:
            publishers = dict(master.getSystemState()[0])
            return {camera: (bool(nodes), any(rosnode.rosnode_ping(n, max_count=1) for n in nodes))
                    for camera, nodes in ((c, publishers.get('/%s/alive' % c, [])) for c in cameras)}
        except Exception:
            return None

    while not rospy.is_shutdown() and not watch.finished:
        for camera, (registered, answering) in (presence() or {}).items():
            watch.on_presence(camera, registered, answering)
        if params['timeout'] and time.monotonic() - start > params['timeout']:
            rospy.logerr('%s: gave up after %g s (%s)', label, params['timeout'], watch.summary())
            raise SystemExit(1)
        time.sleep(0.5)
    time.sleep(0.5)
    failed = [c for c, s in watch.state.items() if s == EXITED]
    if failed:
        rospy.logwarn('%s: calibrator of %s exited without reporting done; see its log above',
                      label, ', '.join(sorted(failed)))
    rospy.loginfo('%s done (%s). Shutting down...', label, watch.summary())


SUPERVISOR_DOC = """%s supervisor: ends the calibration launch once every camera's calibrator is done.

Subscribes: /<camera>/alive (std_msgs/Bool) for each camera of ~cameras. A camera is done when its
last alive was false or its calibrator has exited; the node then exits (launched required, it ends the
launch)."""
