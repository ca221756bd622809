"""Monte Carlo sweeps with the batch runner: samples are functions of their seed, a rerun
gives the same row, local processes and a Dask cluster give the same rows, the report
lists the failures, bad sweep files are named."""

import csv
import math

import pytest
import yaml

from auv_batch.sweep import (REPORT_METRICS, Sweep, classify, load_sweep, plant_vehicle,
                             sample)
from auv_batch.sweep_report import engine_lines
from auv_batch.sweep_run import run_one, run_sweep
from auv_common.params import ConfigError
from auv_common.vehicle import HYDRODYNAMIC_COEFFICIENTS
from figure_checks import assert_not_blank


def write_sweep(tmp_path, runs=2, duration=30.0, threshold=5.0, **sample):
    """A short sweep (both methods, `duration` s) in tmp_path; returns the Sweep."""
    for method, law in (('m1', None), ('m2', 'pid')):
        params = {'runner': {'ros__parameters': {'name': method, 'duration': duration}}}
        if law:
            params['guidance'] = {'ros__parameters': {'law': 'classic_ilos'}}
            params['autopilot'] = {'ros__parameters': {'law': law}}
        (tmp_path / f'{method}.yaml').write_text(yaml.safe_dump(params))
    default_sample = {
        'current': {'speed': {'uniform': [0.1, 0.3]}, 'direction': {'uniform': [0.0, 1.5]},
                    'vertical': {'uniform': [-0.01, 0.01]}},
        'coefficients': {'all': {'uniform': [0.8, 1.2]}, 'X_uu': {'normal': [1.0, 0.05]}},
        'overrides': {'plant': {
            'current.model': {'choice': ['constant', 'gauss_markov']},
            'current.gauss_markov.elevation.min': -0.1,
            'current.gauss_markov.elevation.max': 0.1,
            'initial.eta': [{'uniform': [-2.0, 2.0]}, {'uniform': [-2.0, 2.0]}, 0.0, 0.0, 0.0,
                            {'uniform': [-0.2, 0.2]}]}}}
    default_sample.update(sample)
    path = tmp_path / 'sweep.yaml'
    path.write_text(yaml.safe_dump({'sweep': {
        'name': 'test', 'methods': {'m1': 'm1.yaml', 'm2': 'm2.yaml'}, 'runs': runs,
        'seed': 7, 'sample': default_sample,
        'failure': {'require_complete': False, 'max_rms_cross_track_m': threshold}}}))
    return load_sweep(path)


def same(a, b):
    """Rows equal, NaN equal to NaN."""
    def key(v):
        return 'nan' if isinstance(v, float) and math.isnan(v) else v
    return {k: key(v) for k, v in a.items()} == {k: key(v) for k, v in b.items()}


def test_sample_is_a_function_of_its_seed(tmp_path):
    sweep = write_sweep(tmp_path)
    a, b, c = sample(sweep, 11), sample(sweep, 11), sample(sweep, 12)
    assert a == b
    assert a.values != c.values
    # every hydrodynamic coefficient has its own factor, X_uu from its own distribution
    assert set(a.factors) == set(HYDRODYNAMIC_COEFFICIENTS)
    inside = [0.8 <= f <= 1.2 for k, f in a.factors.items() if k != 'X_uu']
    assert all(inside) and len(set(a.factors.values())) == len(a.factors)
    vx, vy, vz = a.overrides['plant']['current.velocity']
    assert 0.1 <= math.hypot(vx, vy) <= 0.3 and abs(vz) <= 0.01
    assert a.overrides['plant']['current.seed'] == 11
    assert -2.0 <= a.overrides['plant']['initial.eta'][0] <= 2.0


def test_rerunning_a_seed_gives_the_same_row(tmp_path):
    sweep = write_sweep(tmp_path)
    first = run_one(sweep, 'm1', 8)
    again = run_one(sweep.to_dict(), 'm1', 8)
    first.pop('wall_s'), again.pop('wall_s')
    assert same(first, again)
    other = run_one(sweep, 'm1', 9)
    assert other['rms_y_e_m'] != first['rms_y_e_m']
    assert first['status'] == 'duration' and first['sim_s'] == pytest.approx(30.0)
    # the plant saw the sampled coefficients: nominal coefficients give another trajectory
    (tmp_path / 'nominal').mkdir()
    nominal = write_sweep(tmp_path / 'nominal', coefficients={})
    same_env = run_one(nominal, 'm1', 8)
    assert abs(same_env['rms_y_e_m'] - first['rms_y_e_m']) > 1e-6


def test_plant_vehicle_scales_each_coefficient(tmp_path):
    from auv_bringup.scenario import load_scenario
    scenario = load_scenario()
    nominal = plant_vehicle(scenario, {})
    scaled = plant_vehicle(scenario, {'X_uu': 2.0, 'N_ur': 0.5})
    assert scaled.X_uu == pytest.approx(2.0 * nominal.X_uu)
    assert scaled.N_ur == pytest.approx(0.5 * nominal.N_ur)
    assert scaled.M_uq == nominal.M_uq and scaled.mass == nominal.mass


def test_local_sweep_and_dask_cluster_give_the_same_rows(tmp_path):
    from distributed import Client, LocalCluster
    sweep = write_sweep(tmp_path, runs=2, threshold=0.05)
    local = run_sweep(sweep, tmp_path / 'local', workers=2, progress=False)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        dask = run_sweep(sweep, tmp_path / 'dask', scheduler=client, progress=False)

    def rows(path):
        with open(path, newline='') as stream:
            out = {(r['method'], r['seed']): r for r in csv.DictReader(stream)}
        for r in out.values():
            r.pop('wall_s')
        return out
    a, b = rows(local), rows(dask)
    assert sorted(a) == [('m1', '7'), ('m1', '8'), ('m2', '7'), ('m2', '8')]
    assert a == b
    # each run ran compiled (auv_batch.compiled_loop), and the row says so
    assert {r['engine'] for r in a.values()} == {'compiled'}, {r['engine'] for r in a.values()}
    # a row of the sweep is the rerun of its seed
    rerun = run_one(sweep, 'm2', 8)
    assert float(a[('m2', '8')]['rms_y_e_m']) == rerun['rms_y_e_m']
    # 30 s runs never converge to 0.05 m: every run is a failure, listed with its seed
    report = (tmp_path / 'local' / 'report.md').read_text()
    assert all(r['failure'] for r in a.values())
    for method, seed in a:
        assert f'| {method} | {seed} |' in report
    assert '--rerun SEED' in report and 'q50' in report
    assert '4 of 4 runs ran compiled (auv_batch.compiled_loop).' in report
    # the box plots: one panel per metric, four a row (4.2 x 3.44 in each for names of
    # two letters, at 90 dpi), not blank
    rows_of_panels = math.ceil(len(REPORT_METRICS) / 4)
    assert_not_blank(tmp_path / 'local' / 'figures' / 'boxplots.png', 4 * 4.2 * 90,
                     rows_of_panels * (3.2 + 0.12 * 2) * 90)


def test_failure_classification():
    sweep = Sweep(name='x', methods={}, runs=1, seed=0, overrides={}, current={},
                  coefficients={}, max_rms_cross_track_m=1.0, require_complete=True)
    good = {'t_converge_s': 50.0, 'rms_cross_track_conv_m': 0.3}
    assert classify(good, sweep, 'complete', '') == ''
    assert classify(good, sweep, 'duration', '') == 'incomplete'
    assert classify({**good, 'rms_cross_track_conv_m': 1.5}, sweep, 'complete', '') == \
        'cross_track'
    assert classify({**good, 't_converge_s': math.nan}, sweep, 'complete', '') == \
        'not_converged'
    assert classify(good, sweep, 'error', 'AttitudeSingularityError: pitch') == \
        'AttitudeSingularityError'


def test_a_diverging_run_is_a_failure_not_a_crash(tmp_path):
    # pitched up 83 deg and pitching at 3 rad/s: the pitch passes 85 deg in the first
    # period (AttitudeSingularityError); the sweep records it and goes on
    sweep = write_sweep(tmp_path, runs=1, overrides={'plant': {
        'initial.eta': [0.0, 0.0, 0.0, 0.0, 1.45, {'uniform': [-0.1, 0.1]}],
        'initial.nu': [0.0, 0.0, 0.0, 0.0, 3.0, 0.0]}})
    row = run_one(sweep, 'm1', 3)
    assert row['status'] == 'error' and row['failure'] == 'AttitudeSingularityError'
    assert row['sim_s'] == 0.0 and 'theta' in row['error']


@pytest.mark.parametrize('change, message', [
    ({'coefficients': {'X_nope': 1.0}}, 'X_nope'),
    ({'current': {'speed': {'gauss': [0, 1]}, 'direction': 0.0, 'vertical': 0.0}},
     'distribution'),
    ({'current': {'speed': 0.1}}, 'give all of'),
    ({'overrides': {'plant': {'x': {'uniform': [2.0, 1.0]}}}}, 'low <= high'),
])
def test_bad_sweep_file_is_named(tmp_path, change, message):
    with pytest.raises(ConfigError, match=message):
        write_sweep(tmp_path, **change)


def test_unknown_scenario_key_is_a_config_error_row(tmp_path):
    sweep = write_sweep(tmp_path, overrides={'plant': {'no.such.key': 1.0}})
    row = run_one(sweep, 'm1', 1)
    assert row['status'] == 'config_error' and 'no.such.key' in row['error']
    assert row['failure'] == 'config_error'


def test_the_report_says_how_many_runs_ran_compiled_and_why_the_others_did_not():
    rows = [{'engine': 'compiled'}, {'engine': 'compiled'},
            {'engine': 'the Python steps (BatchRun): sensors on'},
            {'engine': 'the Python steps (BatchRun): sensors on'}, {'engine': ''}]
    assert engine_lines(rows) == [
        '2 of 5 runs ran compiled (auv_batch.compiled_loop).', '- 1 run: not run',
        '- 2 runs: the Python steps (BatchRun): sensors on', '']
