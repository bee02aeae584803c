"""The analysis' figures, as the original draws them (matplotlib without a display), each written as
PDF and PNG and closed."""
import numpy as np

from tycho_common.files import atomic_output

PER_BAG_SIZE = (15, 4.8)       # in
SUMMARY_SIZE = (18, 10)
RATE_LIMITS = (-0.02, 1.02)    # the original's [0, 1] hid the boxes and points at 0 and 1 behind the frame


def _pyplot():
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def save(figure, stem):
    """Writes `stem`.pdf and `stem`.png (no creation date in the PDF, so reruns give the same file);
    returns their paths."""
    paths = [stem + '.pdf', stem + '.png']
    with atomic_output(paths[0]) as temporary:
        figure.savefig(temporary, format='pdf', metadata={'CreationDate': None})
    with atomic_output(paths[1]) as temporary:
        figure.savefig(temporary, format='png', dpi=100)
    _pyplot().close(figure)
    return paths


def bag_figure(stem, tags, camera_rates, mean):
    """Per-bag scatter: each camera's rate vs tag ID (x markers), the mean as a black dashed line with
    circles. camera_rates: [(label, (tags,) rates)]."""
    plt = _pyplot()
    figure, axes = plt.subplots(figsize=PER_BAG_SIZE)
    for label, rates in camera_rates:
        axes.scatter(tags, rates, marker='x', label=label)
    axes.plot(tags, mean, 'ko--', label='Mean')
    axes.legend(loc='best')
    axes.set_ylim(*RATE_LIMITS)
    axes.set_ylabel('Detection rate')
    axes.set_xlabel('E-puck ID')
    axes.set_xticks(tags)
    axes.grid(axis='x')
    return save(figure, stem)


def _boxes(axes, matrix, positions, title):
    columns = [column[np.isfinite(column)] for column in np.asarray(matrix, float).T]
    axes.boxplot(columns, positions=positions, notch=True, patch_artist=True, boxprops={'facecolor': 'white'},
                 flierprops={'marker': 'x'})
    axes.set_title(title)
    axes.set_ylim(*RATE_LIMITS)
    axes.set_ylabel('Detection rate')
    axes.set_xlabel('E-puck ID')
    axes.grid(axis='x')


def summary_figure(stem, tags, matrix, order):
    """Notched box plots of the per-bag mean rates (rows of `matrix`, a column per tag): top unsorted,
    bottom with position r holding the tag `order[r]` (descending median, ties lower ID first)."""
    plt = _pyplot()
    figure, (top, bottom) = plt.subplots(2, 1, figsize=SUMMARY_SIZE, constrained_layout=True)
    positions = list(range(len(tags)))
    _boxes(top, matrix, positions, 'Unsorted')
    top.set_xticks(positions)
    top.set_xticklabels([str(t) for t in tags])
    column = {tag: k for k, tag in enumerate(tags)}
    _boxes(bottom, np.asarray(matrix, float)[:, [column[t] for t in order]], positions, 'Sorted by descending median')
    bottom.set_xticks(positions)
    bottom.set_xticklabels([str(t) for t in order])
    return save(figure, stem)
