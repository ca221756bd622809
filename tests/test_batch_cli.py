"""The batch CLI (python -m auv_batch.batch): the run's metrics table, the one of
`compare` (auv_eval.compare.run_section), and no numpy warning on short runs: a metric
without samples is n/a (NaN) on purpose (docs/compare.md)."""

import dataclasses
import math
import warnings

import numpy as np
import pytest

from auv_batch.batch import BatchRun, batch_metrics, main as batch_main, run_batch
from auv_bringup.scenario import load_scenario
from auv_eval.compare import run_section
from auv_eval.metrics import METRIC_TABLE

SCENARIO = """\
/**/runner:
  ros__parameters:
    name: {name}
    duration: {duration}
/**/path:
  ros__parameters:
    path:
      waypoints: [0.0, 0.0, 5.0, {length}, 0.0, 5.0]
      segment_types: [line]
/**/plant:
  ros__parameters:
    initial:
      eta: [0.0, {offset}, 5.0, 0.0, 0.0, 0.0]
"""


def _scenario(tmp_path, name, length=60.0, duration=100.0, offset=0.0):
    path = tmp_path / f'{name}.yaml'
    path.write_text(SCENARIO.format(name=name, length=length, duration=duration,
                                    offset=offset))
    return str(path)


def _table_row(lines, label):
    """The value cell of the row `label` of a printed metrics table."""
    cell = label.replace('|', '\\|')
    row = next(line for line in lines if line.startswith(f'| {cell} |'))
    return row.split(' | ')[1]


@pytest.mark.parametrize('name, length, duration, offset, converges', [
    ('line60', 60.0, 100.0, 0.0, True),      # a 60 m line: shorter than the old 100 s window
    ('offset_20s', 60.0, 20.0, 30.0, False),  # 30 m off the path for 20 s: never converges
])
def test_batch_cli_prints_the_compare_table_without_warnings(
        tmp_path, capsys, name, length, duration, offset, converges):
    file = _scenario(tmp_path, name, length, duration, offset)
    with warnings.catch_warnings():
        warnings.simplefilter('error')          # any RuntimeWarning fails the test
        assert batch_main([file]) == 0
        expected = run_section(batch_metrics(run_batch(load_scenario([file])), name))
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith(f'{name}: ')
    start = out.index(f'## Run {name}')
    assert out[start - 1:] == expected        # compare's section of this run, line by line
    labels = [label for _key, label, *_ in METRIC_TABLE]
    assert len(labels) > 50 and all(_table_row(out, label) for label in labels)
    rms_conv = _table_row(out, 'RMS y_e after convergence')
    if converges:
        # method 1 (the scenario's) tracks the line at 0.37 m; method 2 at 0.43 m
        assert 0.3 < float(rms_conv) < 0.4
        assert float(_table_row(out, 'path completed')) == 100
    else:
        assert rms_conv == 'n/a' and _table_row(out, 'convergence time (|P_e1| <= band)') \
            == 'n/a'
        assert any(line.startswith('Not computed: |P_e1| never stayed') for line in out)


def test_metrics_of_runs_of_one_to_a_few_samples_are_nan_without_warnings(tmp_path):
    """Cut a 60 m line run to 1, 2, 3, 50 samples (5 s: inside the 10 s convergence hold)
    and to 101 (never 10 s in the band): the metrics that need more samples are NaN, the
    others numbers, and numpy says nothing."""
    scenario = load_scenario([_scenario(tmp_path, 'line60')])
    full = BatchRun(scenario).run(True)
    assert len(full.t) > 400

    def cut(n):
        extra = {k: v[:n] if isinstance(v, np.ndarray) else v for k, v in full.extra.items()}
        arrays = {k: getattr(full, k)[:n] for k in
                  ('t', 'eta', 'nu_r', 'errors', 's', 'actuators', 'commands')}
        return dataclasses.replace(full, extra=extra, **arrays)

    with warnings.catch_warnings():
        warnings.simplefilter('error')
        m = {n: batch_metrics(cut(n)) for n in (1, 2, 3, 50, 101)}
    one = m[1]
    assert one.samples == 1 and math.isfinite(one.rms_y_e_m)
    for key in ('stern_plane_tv_radps', 'rudder_cmd_tv_radps', 'propeller_rate_limited_share',
                'stern_plane_tv_steady_radps'):
        assert math.isnan(getattr(one, key)), key
    assert math.isfinite(m[2].stern_plane_tv_radps)
    # 5 s inside the band: the hold window is cut at the end of the run (t_c = 0)
    assert m[50].t_converge_s == 0.0 and math.isfinite(m[50].rms_y_e_conv_m)
    # 10 s, out of the band at the end: no convergence, every after-convergence metric NaN
    late = m[101]
    assert math.isnan(late.t_converge_s)
    for key in ('rms_y_e_conv_m', 'max_z_e_conv_m', 'speed_error_rms_mps',
                'target_speed_error_mean_mps', 'alpha_hat_error_rms_rad',
                'rudder_sat_share_conv', 'steady_y_mean_m', 'stern_plane_tv_steady_radps'):
        assert math.isnan(getattr(late, key)), key
    assert math.isfinite(late.rms_y_e_m) and math.isfinite(late.rudder_sat_share)
