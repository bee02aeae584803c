"""The ArUco analysis as a program: the bags of a directory → per-bag figures, the summary figures, the
rates as CSV and the ranking of the tags (rosrun tycho_aruco aruco_analysis.py --help)."""
import argparse
import os
import sys

import numpy as np

from tycho_aruco.bags import BagDirectoryError, bag_files, read_bag
from tycho_aruco.figures import bag_figure, summary_figure
from tycho_aruco.rates import (MATCH_WINDOW, TAG_HALF_DIAGONAL, CameraRates, bag_means, camera_rates, rate_of,
                               ranking, rates_csv)
from tycho_common.files import write_atomically

SUMMARY = 'epuck_detection_rates'
DESCRIPTION = """Detection rate of each ArUco tag per camera, from bags recorded while the printed
dictionary is moved under the cameras (record them with
`roslaunch tycho_launchers aruco_record.launch`). Reads every *.bag of BAG_DIR (sorted by name; the
analysis' own outputs and other files are ignored, *.bag.active files are reported and skipped) and
writes into --output: <bag>.pdf/.png per bag (each camera's rate and their mean vs tag ID),
epuck_detection_rates.pdf/.png (notched box plots of the per-bag means, unsorted and sorted by
descending median), epuck_detection_rates_in_view.pdf/.png (the same with the in-view rate) and
epuck_detection_rates.csv; then prints the ranking of the tags, best first.

rate: frames in which the camera published the tag ÷ frames its tracker processed (the original's
definition: a tag out of the camera's view counts as missed). rate in view: the same over only the
frames in which the camera could see the tag (its pose, from any camera, inside the camera's view
recorded on /<camera>/view)."""


def parse_arguments(argv):
    parser = argparse.ArgumentParser(prog='aruco_analysis.py', description=DESCRIPTION,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('bag_dir', nargs='?', default=os.path.join('..', 'rosbags'), metavar='BAG_DIR',
                        help='directory of the bags (default: ../rosbags, relative to the current directory, as '
                             'the original)')
    parser.add_argument('--output', metavar='DIR', help='where the figures and the CSV go (default: BAG_DIR)')
    parser.add_argument('--cameras', nargs='+', metavar='CAMERA',
                        help='camera namespaces, or indices N for camera_N (default: every camera in each bag)')
    parser.add_argument('--tags', type=int, default=50, metavar='N', help='tag IDs 0 … N-1 (default 50: DICT_4X4_50)')
    parser.add_argument('--margin', type=float, default=TAG_HALF_DIAGONAL, metavar='M',
                        help='m a tag\'s centre must be inside a camera\'s view to count as in view (default %g)'
                             % TAG_HALF_DIAGONAL)
    parser.add_argument('--window', type=float, default=MATCH_WINDOW, metavar='S',
                        help='s between a frame and the pose that places the tag in it (default %g)' % MATCH_WINDOW)
    args = parser.parse_args(argv)
    args.cameras = [('camera_%s' % c if c.isdigit() else c.strip('/')) for c in args.cameras or []]
    if args.tags < 1:
        parser.error('--tags must be at least 1')
    return args


def camera_label(name):
    """'Camera 2' for camera_2 (the original's legends), else the camera's name."""
    index = name[len('camera_'):]
    return 'Camera %s' % (index if name.startswith('camera_') and index.isdigit() else name)


def frames_text(per_camera):
    return ', '.join('%s %d' % (camera, rates.frames) for camera, rates in per_camera.items())


def analyse(args, out=sys.stdout):
    """Runs the analysis; the exit status (0, or 2 with one line on stderr saying why)."""
    try:
        bags, skipped = bag_files(args.bag_dir)
    except BagDirectoryError as error:
        print('aruco_analysis: %s' % error, file=sys.stderr)
        return 2
    output = args.output or args.bag_dir
    os.makedirs(output, exist_ok=True)
    for path, why in skipped:
        print('%s: skipped: %s' % (os.path.basename(path), why), file=out)
    if not bags:
        print('aruco_analysis: no .bag file in %s: record some with `roslaunch tycho_launchers aruco_record.launch`'
              % os.path.abspath(args.bag_dir), file=sys.stderr)
        return 2
    tags = list(range(args.tags))
    results, figures = [], []
    for k, path in enumerate(bags):
        name = os.path.basename(path)
        try:
            contents = read_bag(path)
        except Exception as error:   # rosbag raises several types for a damaged file
            print('[%d/%d] %s: skipped: cannot read it (%s: %s)' % (k + 1, len(bags), name, type(error).__name__,
                                                                     error), file=out)
            continue
        per_camera = {}
        for camera in args.cameras or list(contents.cameras):
            if camera in contents.cameras:
                per_camera[camera] = camera_rates(contents.cameras, camera, tags, args.margin, args.window)
            else:
                per_camera[camera] = CameraRates(0, np.zeros(len(tags), np.int64), None, None)
        missing = [c for c, r in per_camera.items() if r.frames == 0]
        no_view = [c for c, r in per_camera.items() if r.frames and r.frames_in_view is None]
        notes = ''
        late = ['%s %.1f s' % (c, s) for c, s in sorted(contents.settled.items()) if s > 0]
        if contents.recorder_problem:
            notes += '; its recorder never confirmed the start (%s): record it again' % contents.recorder_problem[:200]
        if contents.confirmed:
            notes += '; counted from the recorder\'s confirmed start%s' % (' (%s in)' % ', '.join(late) if late else '')
        elif late:
            notes += '; left out at the start, until rosbag recorded every tag seen there: %s' % ', '.join(late)
        if missing:
            notes += '; no frames from %s (its rates are left out)' % ', '.join(missing)
        if no_view:
            notes += '; no /<camera>/view recorded for %s (no rate in view)' % ', '.join(no_view)
        print('[%d/%d] %s: %.1f s; frames %s%s' % (k + 1, len(bags), name, contents.duration,
                                                   frames_text(per_camera), notes), file=out)
        if len(missing) == len(per_camera):
            print('    left out: no camera has frames (was the tracking system running?)', file=out)
            continue
        results.append((name, per_camera))
        figures += bag_figure(os.path.join(output, name), tags,
                              [(camera_label(c), rate_of(r)) for c, r in per_camera.items()],
                              bag_means(per_camera)[0])
    if not results:
        print('aruco_analysis: none of the %d bags in %s has frames to analyse' % (len(bags), args.bag_dir),
              file=sys.stderr)
        return 2
    write_atomically(os.path.join(output, SUMMARY + '.csv'), rates_csv(results, tags))
    means = np.array([bag_means(per_camera)[0] for _, per_camera in results])
    in_view = np.array([bag_means(per_camera)[1] for _, per_camera in results])
    order = ranking(means, tags)
    figures += summary_figure(os.path.join(output, SUMMARY), tags, means, order)
    print('Tags by detection rate, best first (median over %d bags of the mean over cameras; a tag out of a '
          'camera\'s view counts as missed):\n%s' % (len(results), ' '.join(map(str, order))), file=out)
    if np.isfinite(in_view).any():
        order_in_view = ranking(in_view, tags)
        figures += summary_figure(os.path.join(output, SUMMARY + '_in_view'), tags, in_view, order_in_view)
        print('Tags by detection rate in view, best first (only the frames in which each camera could see the '
              'tag):\n%s' % ' '.join(map(str, order_in_view)), file=out)
    print('Rates: %s' % os.path.join(output, SUMMARY + '.csv'), file=out)
    print('Figures:\n  %s' % '\n  '.join(figures), file=out)
    return 0


def main(argv=None):
    return analyse(parse_arguments(sys.argv[1:] if argv is None else argv))
