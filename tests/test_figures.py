"""The figures show what the text says about them (auv_eval.figures, the Monte Carlo box
plots): the errors' second column starts at the runs' convergence and is scaled to it,
Fig. 6 is scaled past the start from rest, Fig. 7 has the actuators' limits, the box
plots carry the metrics' units in deg/s; the runs are named by their method, each run's
convergence line stands where the report's metrics put it, Fig. 8 zooms u_r - u_rd
after the convergence. Synthetic runs: no ROS, no bag."""

import math

import matplotlib
import numpy as np
import pytest

from auv_bag.bag_reader import RunData, Series
from auv_batch.sweep_report import box_plots, metric_axis
from auv_eval import figures

matplotlib.use('Agg')


def run_with_errors(name, t, x, y, z, extra=None):
    series = {'path/errors': Series((t * 1e9).astype(np.int64),
                                    {'x_e': x, 'y_e': y, 'z_e': z, 'theta_e': 0 * t,
                                     'psi_e': 0 * t})}
    series.update(extra or {})
    return RunData(name=name, bag_dir='', series=series)


def decaying(t, start, tau):
    return start * np.exp(-t / tau)


def test_settled_time_is_the_latest_convergence():
    t = np.arange(0.0, 300.0, 0.1)
    fast = run_with_errors('fast', t, 0 * t, decaying(t, 20.0, 10.0), 0 * t)
    slow = run_with_errors('slow', t, 0 * t, decaying(t, 20.0, 30.0), 0 * t)
    # |y_e| = 20 exp(-t/tau) <= 1 m from t = tau ln 20 (30.0 s, 89.9 s) on, and stays.
    assert figures.settled_time([fast]) == pytest.approx(10.0 * math.log(20.0), abs=0.11)
    assert figures.settled_time([fast, slow]) == pytest.approx(30.0 * math.log(20.0), abs=0.11)
    # A run that leaves the band again later still converged first at its first hold.
    bump = run_with_errors('bump', t, 0 * t, decaying(t, 20.0, 10.0) + 3.0 * (abs(t - 200) < 5),
                           0 * t)
    assert figures.settled_time([bump]) == pytest.approx(10.0 * math.log(20.0), abs=0.11)
    # Never within the band: half of the run.
    never = run_with_errors('never', t, 0 * t, 5.0 + 0 * t, 0 * t)
    assert figures.settled_time([never]) == pytest.approx(149.95, abs=0.1)


def test_errors_right_column_is_scaled_after_convergence():
    t = np.arange(0.0, 300.0, 0.1)
    y = decaying(t, 20.0, 10.0) + 0.2 * np.sin(t / 5.0)
    run = run_with_errors('m', t, 0 * t, y, 0 * t)
    fig = figures.errors_figure([run])
    y_whole, y_zoom = fig.axes[2], fig.axes[3]
    assert y_whole.get_ylim()[1] > 19.0
    low, high = y_zoom.get_ylim()
    # From the convergence on: the 1 m band's edge and the 0.2 m wiggle, not the 20 m start.
    assert -0.4 < low < -0.15 and 1.0 < high < 1.4
    assert y_zoom.get_xlim()[0] == pytest.approx(figures.settled_time([run]))


def test_estimates_scaled_past_the_start():
    t = np.arange(0.0, 100.0, 0.1)
    alpha = np.where(t < 1.0, 1.5, 0.02)        # the spike of a start from rest (rad)
    truth = Series((t * 1e9).astype(np.int64), {'alpha': alpha, 'beta': 2 * alpha})
    run = run_with_errors('m', t, 0 * t, 0 * t, 0 * t, {'truth/state': truth})
    fig = figures.estimates_figure([run])
    assert fig.axes[0].get_ylim()[1] < 2.0   # deg: 1.15 deg, not the 86 deg spike


def test_box_plot_axes_have_words_and_deg_per_s():
    assert metric_axis('rudder_tv_radps')[1:] == ('deg/s', 180.0 / math.pi)
    assert metric_axis('rms_cross_track_conv_m')[1] == 'm'
    title, unit, scale = metric_axis('path_fraction')
    assert (unit, scale) == ('%', 100.0) and title == 'path completed'


def test_box_plots_label_every_panel(tmp_path, monkeypatch):
    rows = [{'method': m, 'rudder_tv_radps': 0.01 * (i + 1), 'rms_y_e_conv_m': 0.1 * i}
            for m in ('method1', 'projected_clothoid') for i in range(5)]
    made = []
    import matplotlib.figure
    monkeypatch.setattr(matplotlib.figure.Figure, 'savefig',
                        lambda fig, path, **_: made.append(fig))
    box_plots(rows, ['method1', 'projected_clothoid'], str(tmp_path / 'b.png'),
              metrics=('rudder_tv_radps', 'rms_y_e_conv_m'))
    first, second = made[0].axes[:2]
    assert first.get_ylabel() == 'deg/s' and second.get_ylabel() == 'm'
    assert first.get_ylim()[1] > 0.05 * 180 / math.pi * 0.9   # drawn in deg/s, not rad/s
    assert all(label.get_rotation() == 30 for label in first.get_xticklabels())


def described(name, description, t, y, extra=None):
    run = run_with_errors(name, t, 0 * t, y, 0 * t, extra)
    run.scenario = {'/**/runner': {'ros__parameters': {'name': name,
                                                       'description': description}},
                    '/**/guidance': {'ros__parameters': {'law': 'classic_ilos'}},
                    '/**/autopilot': {'ros__parameters': {'law': 'pid'}}}
    return run


def speeds(t, u_r):
    stamps = (t * 1e9).astype(np.int64)
    return {'water_velocity': Series(stamps, {'u_r': u_r}),
            'guidance/reference': Series(stamps, {'u_rd': 1.0 + 0 * t})}


def two_methods():
    """Method 1 converges at 20 ln 20 = 59.9 s, method 2 at 40 ln 20 = 119.8 s; their
    speed errors after the start differ by millimetres per second."""
    t = np.arange(0.0, 300.0, 0.1)
    start = np.where(t < 20.0, -1.0, 0.0)          # u_r - u_rd: -1 m/s at the start
    one = described('method1', 'Yao et al. 2019, method 1: improved ILOS + BASMC, '
                    'REMUS-100, current [0.2, 0.2, 0] m/s', t, decaying(t, 20.0, 20.0),
                    speeds(t, 1.0 + start + 0.002 * np.sin(t / 7.0)))
    two = described('method2', 'Yao et al. 2019, method 2: classic ILOS (Caharija 2016) '
                    '+ PID, REMUS-100', t, decaying(t, 20.0, 40.0),
                    speeds(t, 1.0 + start + 0.005 * np.sin(t / 7.0)))
    return [one, two]




def convergence_lines(ax):
    return {line.get_gid().split()[-1]: line.get_xdata()[0] for line in ax.get_lines()
            if (line.get_gid() or '').startswith('convergence ')}


def test_runs_are_named_by_their_method():
    one, two = two_methods()
    assert figures.run_label(one) == 'method 1: improved ILOS + BASMC'
    assert figures.run_label(two) == 'method 2: classic ILOS (Caharija 2016) + PID'
    other = described('lawnmower', 'Lawnmower survey, 5 legs of 80 m', np.arange(3.0),
                      np.zeros(3))
    assert figures.run_label(other) == 'lawnmower (classic_ilos + pid)'


@pytest.mark.parametrize('kind', figures.TIMED)
def test_convergence_marked_where_the_report_has_it(kind):
    from auv_eval.compare import format_value
    from auv_eval.compute import compute_metrics
    runs = two_methods()
    report = {r.name: compute_metrics(r).t_converge_s for r in runs}
    assert report['method1'] == pytest.approx(20.0 * math.log(20.0), abs=0.11)
    assert report['method2'] == pytest.approx(40.0 * math.log(20.0), abs=0.11)
    fig = figures.build(kind, runs)
    first = fig.axes[0]
    assert convergence_lines(first) == pytest.approx(report)
    texts = [t.get_text() for t in first.texts]
    for t_c in report.values():
        assert f' t_c = {format_value(t_c)} s' in texts
    legend = [t.get_text() for ax in fig.axes if ax.get_legend() for t in
              ax.get_legend().get_texts()]
    assert any(text.startswith('method 1: improved ILOS + BASMC') for text in legend)
    assert not any(text.startswith('method1') for text in legend)


def test_speed_error_panel_is_zoomed_after_convergence():
    fig = figures.speeds_figure(two_methods())
    zoom = fig.axes[1]
    assert zoom.get_ylabel() == 'u_r - u_rd (m/s)'
    low, high = zoom.get_ylim()
    # The two methods' 2 and 5 mm/s, not the -1 m/s of the start.
    assert -0.007 < low < -0.004 and 0.004 < high < 0.007
    labels = [t.get_text() for t in zoom.get_legend().get_texts()]
    assert labels == ['method 1: improved ILOS + BASMC u_r - u_rd',
                      'method 2: classic ILOS (Caharija 2016) + PID u_r - u_rd']
