"""The compiled closed loop (auv_batch.compiled_loop) against BatchRun's Python steps: the
paper's scenario for both methods (current, model uncertainty), runs of the robustness
sweep's samples (a Gauss-Markov current, per-coefficient plant factors, an initial
offset), the path's segments one by one, and the runs it has no compiled form for."""

import collections
import os

import numpy as np
import pytest

from auv_batch.batch import BatchRun, batch_metrics
from auv_batch.compile_source import compiled, fingerprint
from auv_batch.compiled_loop import MAX_INSTANTS, evaluate, not_compiled, path_tuple, \
    run_compiled
from auv_batch.sweep import load_sweep, plant_vehicle, sample
from auv_bringup.scenario import load_scenario
from auv_common.params import config_dir
from auv_common.vehicle_model import AttitudeSingularityError
from auv_controller import autopilot, basmc

SCENARIOS = os.path.join(config_dir(), 'scenarios')
ROBUSTNESS = os.path.join(config_dir(), 'sweeps', 'robustness.yaml')


def python_run(scenario, vehicle=None):
    return BatchRun(scenario, vehicle, fast=True).run(bool(scenario.runner['stop_at_path_end']))


def assert_same_run(compiled, python):
    """Every array of the two BatchResults within 1e-9 (positions in m), same instants."""
    assert compiled.status == python.status and compiled.end == python.end
    assert compiled.t.shape == python.t.shape and np.array_equal(compiled.t, python.t)
    assert np.abs(compiled.eta[:, :3] - python.eta[:, :3]).max() < 1e-9
    for name in ('eta', 'nu_r', 'errors', 's', 'actuators', 'commands'):
        assert np.abs(getattr(compiled, name) - getattr(python, name)).max() < 1e-9, name
    for name in ('nu', 'target', 'reference', 'internals', 'flow', 'wrench', 'target_pose'):
        assert np.abs(compiled.extra[name] - python.extra[name]).max() < 1e-9, name
    assert compiled.extra['internal_fields'] == python.extra['internal_fields']


@pytest.mark.parametrize('method', ['paper_method1.yaml', 'paper_method2.yaml'])
def test_compiled_loop_is_batchrun_over_the_paper_scenario(method):
    scenario = load_scenario(os.path.join(SCENARIOS, method))
    plant = scenario.node('plant')
    # the scenario's current and model uncertainty are in the run
    assert np.linalg.norm(plant['current.velocity']) > 0.2
    assert len(set(plant['uncertainty.multipliers'])) == 3
    compiled, note = run_compiled(scenario)
    assert note == ''
    python = python_run(scenario)
    assert compiled.status == 'complete' and len(compiled.t) > 3000
    assert_same_run(compiled, python)
    a, b = batch_metrics(compiled).scalars(), batch_metrics(python).scalars()
    assert a.keys() == b.keys()
    assert all(np.isclose(a[k], b[k], rtol=1e-9, atol=1e-9, equal_nan=True) for k in a)


@pytest.mark.parametrize('seed', [1000, 1001, 1003])
def test_compiled_loop_is_batchrun_on_robustness_samples(seed):
    """The sweep's samples (both current models among these seeds), to 80 s."""
    sweep = load_sweep(ROBUSTNESS)
    drawn = sample(sweep, seed)
    overrides = {**drawn.overrides, 'runner': {'duration': 80.0}}
    scenario = load_scenario(os.path.join(SCENARIOS, 'paper_method1.yaml'),
                             overrides=overrides)
    vehicle = plant_vehicle(scenario, drawn.factors)
    compiled, note = run_compiled(scenario, vehicle)
    assert note == ''
    python = python_run(scenario, vehicle)
    assert compiled.status == 'duration' and compiled.t[-1] == pytest.approx(80.0)
    assert_same_run(compiled, python)


def test_the_samples_cover_both_current_models():
    sweep = load_sweep(ROBUSTNESS)
    models = {sample(sweep, seed).overrides['plant']['current.model']
              for seed in (1000, 1001, 1003)}
    assert models == {'constant', 'gauss_markov'}


def test_compiled_segments_are_the_paths():
    """evaluate (the segments' frame methods compiled) is Path3D.evaluate on the paper's
    helix, lines and fillet arcs and at their ends: to the last bit or two (CPython's
    math.hypot is its own, numba's the C library's: an arc's theta may differ by 1 ulp)."""
    run = BatchRun(load_scenario(os.path.join(SCENARIOS, 'paper_method1.yaml')))
    path = run.target.path_target.path
    assert {s.kind for s in path.segments} == {'helix', 'line', 'arc'}
    path_arrays, reason = path_tuple(path)
    assert reason == ''
    for s in list(np.linspace(-1.0, path.length + 1.0, 2001)) + list(path.starts):
        point = path.evaluate(s)
        frame, segment = compiled(evaluate)(path_arrays, float(s))
        assert segment == point.segment
        expected = (*map(float, point.position), point.theta, point.psi, point.dtheta_ds,
                    point.cos_theta_dpsi_ds)
        assert np.allclose(frame, expected, rtol=1e-15, atol=1e-15), (s, frame, expected)


@pytest.mark.parametrize('guidance, autopilot, adaptive', [
    ('projected_ilos', 'basmc_aware', False), ('classic_ilos', 'basmc', False),
    ('improved_ilos', 'basmc', True)])
def test_compiled_loop_is_batchrun_with_the_other_laws(guidance, autopilot, adaptive):
    """Every law of the registries in a compiled loop: the projected ILOS and the
    actuator-aware BASMC, one cross pair, and the adaptive thrust map on a plant of 3x
    the thrust; to 120 s of the paper's scenario."""
    base = 'plant_thrust_3x.yaml' if adaptive else 'paper_method1.yaml'
    scenario = load_scenario(os.path.join(SCENARIOS, base), overrides={
        'guidance': {'law': guidance},
        'autopilot': {'law': autopilot, 'actuators.thrust_adaptation': adaptive},
        'runner': {'duration': 120.0}})
    compiled, note = run_compiled(scenario)
    assert note == ''
    python = python_run(scenario)
    assert_same_run(compiled, python)
    assert np.abs(compiled.errors[-100:, 1:3]).max() < 5.0   # it tracks the path
    if adaptive:   # the estimate moved the commanded propeller speed off the model's
        plain = load_scenario(os.path.join(SCENARIOS, base), overrides={
            'runner': {'duration': 120.0}})
        assert np.abs(run_compiled(plain)[0].commands[:, 0] - compiled.commands[:, 0]).max() \
            > 10.0


@pytest.mark.parametrize('layer, overrides, reason', [
    (None, {'/**': {'navigation.filter': 'complementary'}},
     'a node\'s navigation filter is on'),
    (None, {'runner': {'stop_at_path_end': False}}, 'the run goes on after the path\'s end'),
    ('scenarios/clothoid.yaml', {}, 'the path has a transition segment'),   # clothoids
    ('sensors/white_0.1m.yaml', {}, 'the plant\'s sensor model is on'),
])
def test_a_run_with_no_compiled_form_runs_the_python_steps_and_says_so(layer, overrides,
                                                                       reason):
    overrides = {**overrides, 'runner': {'duration': 20.0, **overrides.get('runner', {})}}
    files = [os.path.join(SCENARIOS, 'paper_method1.yaml')]
    if layer:
        files.append(os.path.join(config_dir(), layer))
    scenario = load_scenario(files, overrides=overrides)
    result, note = run_compiled(scenario)
    assert note.startswith('the Python steps (BatchRun): ') and reason in note
    python = python_run(scenario)
    assert result.status == python.status == 'duration'
    assert np.array_equal(result.eta, python.eta)


def test_a_run_longer_than_the_rows_it_would_hold_is_not_compiled():
    """The compiled loop allocates its rows for the whole duration: past MAX_INSTANTS
    (about 100 MB) the run is BatchRun's, and the reason says so."""
    scenario = load_scenario(overrides={'runner': {'duration': 350.0}})
    assert not_compiled(BatchRun(scenario, fast=True), True) == ''
    scenario = load_scenario(overrides={'runner': {'duration': 0.1 * MAX_INSTANTS + 1.0}})
    assert 'control instants' in not_compiled(BatchRun(scenario, fast=True), True)


def test_a_run_that_leaves_the_model_ends_as_batchrun_s():
    """Pitched up at 84.8 deg and pitching at 3 rad/s: the first substep is beyond 85 deg;
    caught, the same status, error and rows as BatchRun's; not caught, the same error."""
    scenario = load_scenario(overrides={
        'runner': {'duration': 60.0},
        'plant': {'initial.eta': [0.0, -20.0, 5.0, 0.0, 1.48, 0.0],
                  'initial.nu': [1.0, 0.0, 0.0, 0.0, 3.0, 0.0]}})
    catch = (AttitudeSingularityError, FloatingPointError)
    compiled, note = run_compiled(scenario, catch=catch)
    python = BatchRun(scenario, fast=True).run(True, catch=catch)
    assert note == '' and compiled.status == python.status == 'error'
    assert compiled.error == python.error and 'beyond +-85 deg' in compiled.error
    assert len(compiled.t) == len(python.t) == 1
    assert np.array_equal(compiled.eta, python.eta)
    with pytest.raises(AttitudeSingularityError, match='beyond'):
        run_compiled(scenario)


def test_a_compiled_function_s_name_follows_what_it_calls():
    """compile_source.fingerprint changes with a callee's code and with a constant read,
    so numba's cache (which checks only the function's own file) never serves old code."""
    def make(callee_body, constant):
        namespace = {'LIMIT': constant}
        exec(f'def callee(x):\n    return {callee_body}\n\n'
             'def caller(x):\n    return callee(x) + LIMIT\n', namespace)
        return namespace['caller']
    base = fingerprint(make('x + 1.0', 2.0))
    assert fingerprint(make('x + 1.0', 2.0)) == base
    assert fingerprint(make('x + 1.5', 2.0)) != base
    assert fingerprint(make('x + 1.0', 3.0)) != base
    assert fingerprint(make('x + 1.0', np.array([2.0]))) != \
        fingerprint(make('x + 1.0', np.array([3.0])))
    assert fingerprint(make('x + 1.0', collections.namedtuple('Pair', 'a b'))) != \
        fingerprint(make('x + 1.0', collections.namedtuple('Pair', 'a c')))


def odd_kernel(state, ref, eta, nu_r, dt, gains, model, mapping):
    """basmc_step with a line numba cannot compile (a format spec in an f-string)."""
    label = f'{dt:.3f}'
    return basmc.basmc_step(state, ref, eta, nu_r, dt, gains, model, mapping) if label else None


class OddBASMC(basmc.BASMC):
    LAW = 'odd_basmc'
    KERNEL = staticmethod(odd_kernel)


@pytest.fixture
def odd_basmc():
    entry = autopilot.REGISTRY['basmc']
    autopilot.register('odd_basmc', autopilot.LawEntry(entry.gains, entry.gains_from,
                                                       OddBASMC, 'basmc', 'a test law'))
    yield
    autopilot.unregister('odd_basmc')


def test_a_kernel_numba_cannot_compile_runs_the_python_steps_and_says_so(odd_basmc):
    scenario = load_scenario(os.path.join(SCENARIOS, 'paper_method1.yaml'), overrides={
        'autopilot': {'law': 'odd_basmc'}, 'runner': {'duration': 20.0}})
    result, note = run_compiled(scenario)
    assert note.startswith("the Python steps (BatchRun): the laws' kernels do not compile")
    python = python_run(scenario)
    assert result.status == python.status == 'duration'
    assert np.array_equal(result.eta, python.eta) and len(result.t) == 201
