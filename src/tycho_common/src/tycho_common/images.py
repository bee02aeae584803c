"""Images in: the checks of tycho_common.checks, then the conversion to the array a node works on.
One definition for every image consumer (tracker, cropper, cropper calibration)."""
from tycho_common.checks import Problem, image_problem


def image_array(msg, encoding, bridge, stamps, now, what):
    """(numpy image in `encoding` ('bgr8' or 'mono8'), None) of the sensor_msgs/Image `msg`, or (None,
    Problem) when its fields, its stamp (a StampCheck, against `now`) or its conversion (cv_bridge
    `bridge`) fail. `what` names the receiver in the problem's text."""
    problem = image_problem(msg, what) or stamps.problem(msg.header.stamp.secs, msg.header.stamp.nsecs, now,
                                                         what + ': image')
    if problem:
        return None, problem
    try:
        return bridge.imgmsg_to_cv2(msg, encoding), None
    except Exception as error:   # cv_bridge raises several types; none may stop the node
        return None, Problem('image conversion', '%s: skipped an image with encoding %r (%dx%d): cannot convert '
                             'it to %s (%s). Publish bgr8, rgb8, mono8 or bayer_* images.'
                             % (what, msg.encoding, msg.width, msg.height, encoding, error))
