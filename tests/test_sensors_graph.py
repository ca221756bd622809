"""The sensor model through the whole graph (docs/sensors.md): a run of the paper's
scenario with config/sensors/white_0.1m.yaml. The bag holds the measurements (odometry,
water_velocity) and the truth (truth/odometry, truth/water_velocity); the batch runner
with the same seed sees the same measurements and gives the same trajectory."""

import os

import numpy as np
import pytest

from auv_bag.bag_reader import read_run
from auv_batch.batch import BatchRun
from auv_bringup.run import run_scenario
from auv_bringup.scenario import load_scenario
from auv_common.params import config_dir
from auv_eval.compute import compute_metrics

from domains import domain_for as domain

PAPER = os.path.join(config_dir(), 'scenarios', 'paper_method1.yaml')
WHITE = os.path.join(config_dir(), 'sensors', 'white_0.1m.yaml')


@pytest.fixture(scope='module')
def noisy(tmp_path_factory):
    out = tmp_path_factory.mktemp('sensors')
    scenario = load_scenario([PAPER, WHITE], overrides={'runner': {
        'name': 'white', 'duration': 30.0}})
    result = run_scenario(scenario, out, domain('sensors-graph'), progress=False)
    assert result.ok, f'{result.status}: {result.message}'
    return result


def test_the_bag_holds_truth_and_measurements(noisy):
    data = read_run(noisy.bag_dir)
    measured, truth = data.get('odometry'), data.get('truth/odometry')
    water, true_water = data.get('water_velocity'), data.get('truth/water_velocity')
    common, im, it = np.intersect1d(measured.stamp_ns, truth.stamp_ns, return_indices=True)
    assert len(common) >= 290
    # the measurement at t_k is the truth of t_(k-1) plus 0.1 m of noise
    late = measured['x'][im][1:] - truth['x'][it][:-1]
    assert np.std(late) == pytest.approx(0.1, rel=0.25)
    assert np.std(measured['x'][im] - truth['x'][it]) > np.std(late)
    cw, iw, itw = np.intersect1d(water.stamp_ns, true_water.stamp_ns, return_indices=True)
    assert np.std(water['u_r'][iw][1:] - true_water['u_r'][itw][:-1]) == \
        pytest.approx(0.02, rel=0.25)
    assert compute_metrics(data).judged_on_truth == 1.0


def test_depth_noise_at_the_surface_does_not_leave_the_envelope(noisy):
    """The preset leaves the path's envelope alone (min_depth 0): the start at z = 0 reads
    the vehicle above the surface, but within 5 sigma of the depth the plant declares in
    its odometry (docs/sensors.md, "The envelope on measured depth")."""
    path = noisy.statuses['auv_path/path']
    assert float(path['min_z_m']) < -0.02, path      # the measured depth read z < 0
    assert path['envelope_breaches'] == '0', path


def test_batch_and_graph_see_the_same_measurements(noisy):
    data = read_run(noisy.bag_dir)
    scenario = load_scenario(os.path.join(noisy.run_dir, 'scenario.yaml'))
    batch = BatchRun(scenario).run(bool(scenario.runner['stop_at_path_end']))
    batch_ns = np.round(batch.t * 1e9).astype(np.int64)
    for topic, array, fields in (
            ('truth/odometry', batch.eta, {'x': 0, 'y': 1, 'z': 2}),
            ('odometry', batch.extra['measured_eta'], {'x': 0, 'y': 1, 'z': 2, 'theta': 4})):
        graph = data.get(topic)
        common, gi, bi = np.intersect1d(graph.stamp_ns, batch_ns, return_indices=True)
        assert len(common) == len(batch_ns), topic
        for name, n in fields.items():
            error = np.abs(graph[name][gi] - array[bi, n]).max()
            assert error < 1e-6, f'{topic} {name}: graph and batch differ by {error}'
