"""What every reader of Tycho's bags agrees on: which files of a directory are bags, and when the
recorder's confirmed recording began and ended (its state topic, recorded in the bag)."""
import os
import re

#: The summary bag's topics that readers pick by name: the fused poses, each camera's poses, the
#: calibration each camera's transformer used, and the built-in fusion's record of its ticks; the
#: video bag's images of a camera.
FUSED_TOPIC = re.compile(r'^/epuck_([0-9]+)/odometry/filtered$')
CAMERA_POSE_TOPIC = re.compile(r'^/([^/]+)/epuck_([0-9]+)/odom$')
CALIBRATION_TOPIC = re.compile(r'^/([^/]+)/calibration$')
TICKS_TOPIC = '/fusion/ticks'
VIDEO_IMAGES = '/{camera}/camera/image_rect_color'
RECORDER_STATE = 'tycho_msgs/RecorderState'
NOT_CLOSED = ('still being recorded, or its recorder was killed: if nothing records it, make a copy and '
              '`rosbag reindex` the copy')


def bags_in(directory):
    """(bag paths sorted by name, [(path, why skipped)]) of `directory`: files ending in `.bag`; a
    `.bag.active` file (a recording not closed) is skipped and named; anything else is ignored."""
    bags, skipped = [], []
    for name in sorted(os.listdir(directory)):
        path = os.path.join(directory, name)
        if not os.path.isfile(path):
            continue
        if name.endswith('.bag'):
            bags.append(path)
        elif name.endswith('.bag.active'):
            skipped.append((path, NOT_CLOSED))
    return bags, skipped


def recorder_span(states):
    """(start, end) ns of the confirmed recording from the recorder's state messages [(stamp ns, state)]
    in the bag: the first 'recording', and the first 'stopping' or 'error' after it; None if none."""
    start = next((t for t, state in states if state == 'recording'), None)
    if start is None:
        return None
    end = next((t for t, state in states if t >= start and state in ('stopping', 'error')), None)
    return start, end if end is not None else 2 ** 62
