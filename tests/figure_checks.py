"""What a test can check of a figure file written by the project: that it is the figure
drawn from the runs at the report's resolution (its size in pixels), that it is not a
blank page, and that the errors figure holds each run's y_e, named by what the run is."""

import numpy as np
from matplotlib.image import imread

from auv_bag.bag_reader import read_run
from auv_eval import figures


def assert_not_blank(path, width, height):
    """The PNG at `path` is `width` x `height` pixels with more than 50 colours."""
    image = imread(path)
    assert image.shape[:2] == (round(height), round(width)), (path, image.shape)
    assert len(np.unique(image.reshape(-1, image.shape[2]), axis=0)) > 50, path


def assert_run_figures(figure_dir, bag_dirs):
    """Every figure of auv_eval.figures in `figure_dir` is the one drawn from `bag_dirs`."""
    runs = [read_run(str(bag)) for bag in bag_dirs]
    for name, kind in figures.FIGURES:
        fig = figures.build(kind, runs)
        width, height = fig.get_size_inches() * figures.DPI
        assert_not_blank(figure_dir / name, width, height)
        if kind == 'errors':   # the whole-run y_e panel: one line per run, the bag's y_e
            lines = {line.get_label(): line for line in fig.axes[2].get_lines()}
            for run in runs:
                line = lines[figures.run_label(run)]
                assert np.array_equal(line.get_ydata(), run.series['path/errors']['y_e'])
        figures.plt.close(fig)
