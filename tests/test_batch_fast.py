"""The batch runner's compiled plant (auv_batch.fast_plant) against the reference
batch path (the nodes' objects, Plant in Python), and the metrics of a batch run."""

import math
import os

import numpy as np
import pytest

from auv_batch.batch import BatchRun, batch_metrics, run_batch, run_data
from auv_batch.fast_plant import FastPlant
from auv_bringup.scenario import load_scenario
from auv_common.params import config_dir, vehicle_from_parameters
from auv_dynamics.plant import ActuatorCommand, Plant, PlantConfig, WrenchCommand

PAPER1 = os.path.join(config_dir(), 'scenarios', 'paper_method1.yaml')


@pytest.fixture(scope='module')
def paper_runs():
    scenario = load_scenario(PAPER1)
    return run_batch(scenario), run_batch(scenario, fast=True)


def test_fast_batch_equals_the_reference_over_the_paper_scenario(paper_runs):
    reference, fast = paper_runs
    assert reference.status == fast.status == 'complete'
    assert reference.t.shape == fast.t.shape and len(fast.t) > 3000
    assert np.abs(reference.eta - fast.eta).max() < 1e-9
    assert np.abs(reference.nu_r - fast.nu_r).max() < 1e-9
    assert np.abs(reference.commands - fast.commands).max() < 1e-9


@pytest.mark.parametrize('overrides', [
    {'command_input': 'wrench'},
    {'current.model': 'gauss_markov', 'uncertainty.times': [0.0, 0.35, 0.7],
     'uncertainty.multipliers': [1.3, 0.9, 0.7], 'integration_step': 0.025},
])
def test_fast_plant_equals_plant(overrides):
    """Wrench input; a time-varying current and multiplier switches inside a period."""
    params = load_scenario(overrides={'plant': overrides}).node('plant')
    vehicle = vehicle_from_parameters(params, 'plant')
    config = PlantConfig.from_parameters(params)
    a, b = Plant(vehicle, config), FastPlant(vehicle, config)
    for k in range(200):
        if config.command_input == 'wrench':
            cmd = WrenchCommand(20.0 + 5 * math.sin(0.05 * k), 3 * math.sin(0.03 * k),
                                2 * math.cos(0.04 * k))
        else:
            cmd = ActuatorCommand(120.0, 0.2 * math.sin(0.05 * k), 0.2 * math.cos(0.03 * k))
        oa, ob = a.step(cmd), b.step(cmd)
    assert oa.t == ob.t and oa.t > 19.9
    assert np.abs(np.subtract(oa.eta, ob.eta)).max() < 1e-9
    assert np.abs(np.subtract(oa.nu_r, ob.nu_r)).max() < 1e-9
    assert np.abs(np.subtract(oa.eta, a.config.initial_eta)).max() > 1.0  # it moved


def test_metrics_of_a_batch_run(paper_runs):
    """compute_metrics (the one definition) on the batch arrays: the paper's method 1
    converges and tracks within decimetres."""
    _reference, fast = paper_runs
    m = batch_metrics(fast, 'method1')
    assert m.path_fraction == pytest.approx(1.0)
    # method 1 converges at 55.1 s with 0.34 m RMS y_e; the baseline (method 2) takes
    # 129 s and tracks at 0.94 m: both bounds refuse it
    assert 40.0 < m.t_converge_s < 70.0
    assert m.rms_y_e_conv_m < 0.45 and m.rms_z_e_conv_m < 0.3
    assert m.switches_count >= 4 and not math.isnan(m.alpha_hat_error_rms_rad)
    e = fast.errors[fast.t >= m.t_converge_s]
    assert m.rms_y_e_conv_m == pytest.approx(np.sqrt(np.mean(e[:, 1] ** 2)))
    data = run_data(fast, 'method1')
    assert np.array_equal(data.get('path/errors')['y_e'], fast.errors[:, 1])


def test_plant_vehicle_is_the_plants_only():
    scenario = load_scenario(overrides={'runner': {'duration': 5.0}})
    nominal = vehicle_from_parameters(scenario.node('plant'), 'plant')
    heavy = nominal.replace(X_uu=3.0 * nominal.X_uu)
    run = BatchRun(scenario, plant_vehicle=heavy)
    assert run.plant.vehicle.X_uu == 3.0 * nominal.X_uu
    assert run.autopilot.vehicle.X_uu == nominal.X_uu
    slow = run.run(stop_on_complete=False)
    base = BatchRun(scenario).run(stop_on_complete=False)
    assert slow.nu_r[-1, 0] < base.nu_r[-1, 0] - 1e-3   # three times the drag: slower
