"""The projected ILOS (auv_guidance.projected_ilos), no ROS: where the paper's improved
ILOS locks beside the path (an estimate error beyond atan(Delta_y/Delta_psi), approached
from outside the layer) it converges; the estimates stay inside the projection bounds;
its analytic derivatives equal finite differences and do not jump; beta_hat does not wind
up while the vehicle gathers speed from rest; it meets its targets in batch on
the six scenarios with clothoid transitions and on five with the paper's fillets; bad
gains are named."""

import math
import os

import numpy as np
import pytest

from auv_batch.batch import BatchRun, batch_metrics
from auv_bringup.scenario import load_scenario
from auv_common.params import ConfigError, config_dir
from auv_guidance.ilos import PathFrame, TrackingErrors
from auv_guidance.laws import make_guidance
from auv_guidance.kinematic_loop import LOCK_BETA_HAT, default_parameters, simulate, \
    with_estimates
from auv_guidance.projected_ilos import (ProjectedILOS, ProjectedILOSGains,
                                         adaptation_schedule, alpha_hat_rate, beta_hat_rate,
                                         smooth_projection)

ALPHA, BETA = 0.05, 0.2  # rad
SCENARIOS = os.path.join(config_dir(), 'scenarios')
METHODS = os.path.join(config_dir(), 'methods')


@pytest.fixture(scope='module')
def params():
    return default_parameters()


# --- The false equilibrium, on the kinematic loop ---
def test_paper_law_locks_beside_the_path_where_the_projected_law_converges(params):
    # beta_hat(0) = -0.15: error tan(0.2) + 0.15 = 0.353 > Delta_y/Delta_psi = 1/3, from
    # 10 m off (outside the 2 m layer): plain LOS settles at 6 x 0.353 = 2.116 m > 2 m.
    paper = simulate(with_estimates('improved_ilos', params, beta_hat=LOCK_BETA_HAT),
                     0.0, BETA, y0=10.0, duration=300.0)
    assert paper.final('y') == pytest.approx(6.0 * (math.tan(BETA) - LOCK_BETA_HAT), abs=1e-3)
    assert np.all(paper.internals['beta_hat'] == LOCK_BETA_HAT)   # frozen all along
    assert np.all(paper.internals['k_beta'] == 0.0)
    law = with_estimates('projected_ilos', params, beta_hat=LOCK_BETA_HAT)
    run = simulate(law, 0.0, BETA, y0=10.0, duration=300.0)
    assert abs(run.final('y')) < 1e-3
    assert law.beta_hat == pytest.approx(math.tan(BETA), abs=1e-3)
    # The same in depth: alpha_hat(0) = -0.32, error 0.37 > 2/6, from 10 m above.
    paper = simulate(with_estimates('improved_ilos', params, alpha_hat=-0.32), ALPHA, 0.0,
                     z0=-10.0, duration=300.0)
    assert paper.final('z') == pytest.approx(6.0 * (-0.32 - math.tan(ALPHA)), abs=1e-3)
    law = with_estimates('projected_ilos', params, alpha_hat=-0.32)
    run = simulate(law, ALPHA, 0.0, z0=-10.0, duration=300.0)
    assert abs(run.final('z')) < 1e-3
    assert law.alpha_hat == pytest.approx(math.tan(ALPHA), abs=1e-3)


def one_leg(law, beta_hat):
    """The lawnmower's first leg, lengthened to 300 m, the vehicle starting at rest 10 m
    east of it (downstream of the 0.25 m/s cross current) with the estimate beta_hat."""
    scenario = load_scenario([os.path.join(SCENARIOS, 'lawnmower.yaml')], overrides={
        'guidance': {'law': law}, 'runner': {'duration': 200.0},
        'path': {'path.waypoints': [0.0, 0.0, 10.0, 300.0, 0.0, 10.0],
                 'path.segment_types': ['line']},
        'plant': {'initial.eta': [0.0, 10.0, 10.0, 0.0, 0.0, 0.0]}})
    run = BatchRun(scenario, fast=True)
    run.guidance.beta_hat = beta_hat
    return run.run()


def test_in_batch_the_paper_law_holds_the_offset_and_the_projected_law_does_not():
    late = None
    for law in ('improved_ilos', 'projected_ilos'):
        result = one_leg(law, LOCK_BETA_HAT)
        fields = result.extra['internal_fields']
        internals = result.extra['internals']
        late = result.t >= 100.0
        y = result.errors[late, 1]
        beta_hat = internals[late, fields.index('beta_hat')]
        tan_beta = np.tan(result.extra['flow'][late, 1])
        if law == 'improved_ilos':
            # The lock to avoid: just outside the 2 m layer, k_beta = 0, the estimate frozen
            # at its start while tan(beta) = 0.26.
            assert np.all((y > 2.0) & (y < 2.7)) and np.ptp(y) < 0.2
            assert np.all(internals[late, fields.index('k_beta')] == 0.0)
            assert np.all(beta_hat == LOCK_BETA_HAT)
            assert np.all(tan_beta - beta_hat > math.tan(math.atan(2.0 / 6.0)))
        else:
            assert np.max(np.abs(y)) < 0.05
            assert np.all(np.abs(beta_hat - tan_beta) < 0.05)
    assert np.count_nonzero(late) > 900


# --- The projection ---
def test_smooth_projection_properties():
    bound, margin = 0.7, 0.1
    # Inside the bound, or pointing inwards: unchanged.
    assert smooth_projection(0.5, 0.3, bound, margin) == (0.3, 1.0)
    assert smooth_projection(0.75, -0.3, bound, margin) == (-0.3, 1.0)
    assert smooth_projection(-0.75, 0.3, bound, margin) == (0.3, 1.0)
    # Beyond it, outwards: scaled down linearly to 0 at bound + margin.
    rate, factor = smooth_projection(0.75, 0.3, bound, margin)
    assert factor == pytest.approx(0.5) and rate == pytest.approx(0.15)
    assert smooth_projection(-0.8, -0.3, bound, margin)[0] == pytest.approx(0.0)
    # Continuous across the bound and across rate = 0; never moves the estimate away from
    # a value inside the bound: (estimate - x)(Proj(tau) - tau) <= 0 for |x| <= bound.
    for estimate in np.linspace(-0.8, 0.8, 33):
        for tau in (-0.2, -1e-9, 1e-9, 0.2):
            projected, _ = smooth_projection(estimate, tau, bound, margin)
            assert abs(projected - tau) <= abs(tau)
            for x in (-bound, 0.0, bound):
                assert (estimate - x) * (projected - tau) <= 1e-15
    edge = [smooth_projection(bound + d, 0.2, bound, margin)[0] for d in (-1e-9, 1e-9)]
    assert edge[0] - edge[1] == pytest.approx(0.0, abs=1e-7)


def test_estimates_stay_inside_the_projection_bounds(params):
    # True tan(beta) = 0.9, tan(alpha) = 0.6 beyond the bounds (0.7, 0.4; margin 0.1), from
    # 50 m off: the estimates wind up and stop at bound + margin; the vehicle keeps the
    # plain-LOS offset of the rest, Delta (tan - (bound + margin)). This is why the bound
    # must exceed the vehicle's largest |tan(beta)|, |tan(alpha)|.
    law = make_guidance('projected_ilos', params)
    g = law.gains
    run = simulate(law, math.atan(0.6), math.atan(0.9), y0=50.0, z0=-50.0, duration=400.0)
    assert np.max(np.abs(run.internals['beta_hat'])) <= g.beta_bound + g.margin + 1e-12
    assert np.max(np.abs(run.internals['alpha_hat'])) <= g.alpha_bound + g.margin + 1e-12
    assert law.beta_hat == pytest.approx(g.beta_bound + g.margin, abs=1e-6)
    assert run.final('y') == pytest.approx(g.delta_psi * (0.9 - g.beta_bound - g.margin),
                                           abs=1e-3)
    assert run.final('z') == pytest.approx(-g.delta_theta * (0.6 - g.alpha_bound - g.margin),
                                           abs=1e-3)
    # Within the bounds the same start converges, estimates never beyond bound + margin.
    law = make_guidance('projected_ilos', params)
    run = simulate(law, ALPHA, math.atan(0.5), y0=50.0, z0=-50.0, duration=400.0)
    assert np.max(np.abs(run.internals['beta_hat'])) <= g.beta_bound + g.margin
    assert abs(run.final('y')) < 1e-3 and abs(run.final('z')) < 1e-3
    assert law.beta_hat == pytest.approx(0.5, abs=1e-3)


def test_retune_keeps_the_estimates_and_clips_them_into_a_smaller_bound(params):
    law = make_guidance('projected_ilos', params)
    simulate(law, ALPHA, BETA, y0=3.0, z0=-2.0, duration=200.0)
    kept = law.beta_hat
    assert kept == pytest.approx(math.tan(BETA), abs=1e-3)
    law.retune(ProjectedILOSGains.from_parameters(dict(params, **{'projected.k4': 0.01})))
    assert law.beta_hat == kept and law.gains.k4 == 0.01
    law.retune(ProjectedILOSGains.from_parameters(
        dict(params, **{'projected.beta_bound': 0.1, 'projected.margin': 0.05})))
    law.step(TrackingErrors(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0), PathFrame(0, 0, 0, 0),
             0.1)
    assert law.beta_hat == pytest.approx(0.15)
    with pytest.raises(ValueError, match='outside the projection bound'):
        ProjectedILOS(law.gains, beta_hat=0.2)


# --- Derivatives ---
def test_analytic_derivatives_match_finite_differences_and_do_not_jump(params):
    dt = 0.01
    # tan(beta) = 0.75 > beta_bound: the projection acts during the run, too.
    run = simulate(make_guidance('projected_ilos', params), ALPHA, math.atan(0.75), y0=6.0,
                   z0=-5.0, duration=80.0, dt=dt)
    g = ProjectedILOSGains.from_parameters(params)
    assert np.max(run.internals['beta_hat']) > g.beta_bound   # projection was active
    usable = np.ones(len(run.t), bool)
    usable[:2] = usable[-1] = False  # the initial attitude step; the end
    for name in ('psi_ed', 'theta_ed'):
        angle, rate = getattr(run, name), getattr(run, name + '_dot')
        central = np.r_[0.0, (angle[2:] - angle[:-2]) / (2 * dt), 0.0]
        assert np.max(np.abs(rate[usable])) > 0.01  # the check has something to check
        assert np.max(np.abs(central - rate)[usable]) < 2e-4
    # No boundary-layer switch: the fed-forward rate changes smoothly from step to step,
    # where the paper's law jumps as the error enters its layer.
    paper = simulate(make_guidance('improved_ilos', params), ALPHA, BETA, y0=6.0, z0=-5.0,
                     duration=80.0, dt=dt)
    ours = simulate(make_guidance('projected_ilos', params), ALPHA, BETA, y0=6.0, z0=-5.0,
                    duration=80.0, dt=dt)
    step_paper = np.max(np.abs(np.diff(paper.psi_ed_dot[2:])))
    step_ours = np.max(np.abs(np.diff(ours.psi_ed_dot[2:])))
    assert step_paper > 0.05 and step_ours < 0.01 * step_paper


def test_schedule_is_positive_and_falls_off(params):
    assert adaptation_schedule(0.0, 2.0) == 1.0
    assert adaptation_schedule(2.0, 2.0) == pytest.approx(0.5)
    assert adaptation_schedule(-20.0, 2.0) == pytest.approx(1.0 / 101.0)
    assert adaptation_schedule(1e6, 2.0) > 0.0
    # k_beta: the position schedule times the attitude-lag schedule (w_y = 2 m, 0.3 rad).
    g = ProjectedILOSGains.from_parameters(params)
    full, k_full = beta_hat_rate(1.0, 0.0, 0.0, 0.0, 1.0, g)
    lagging, k_lag = beta_hat_rate(1.0, 0.0, g.lag_psi, 0.0, 1.0, g)
    share = 1.0 / (1.0 + (1.0 / g.width_y) ** 2)
    assert k_full == pytest.approx(share) and k_lag == pytest.approx(0.5 * share)
    assert lagging == pytest.approx(0.5 * full) and full > 0.0
    # beta_hat adapts at the surge speed over ground: in proportion to it, not at rest
    # nor drifting backwards (the schedule's share is the same).
    assert beta_hat_rate(1.0, 0.0, 0.0, 0.0, 0.4, g) == (pytest.approx(0.4 * full), k_full)
    assert beta_hat_rate(1.0, 0.0, 0.0, 0.0, 0.0, g)[0] == 0.0
    assert beta_hat_rate(1.0, 0.0, 0.0, 0.0, -0.2, g)[0] == 0.0
    rate, k_alpha = alpha_hat_rate(-1.0, -g.lag_theta, 0.0, g)
    assert k_alpha == pytest.approx(0.5 / (1.0 + (1.0 / g.width_z) ** 2)) and rate > 0.0


def test_attitude_lag_schedule_stops_the_windup_of_alpha_hat():
    # The paper's path without model error, current 0.15 m/s with 0.005 m/s down, start
    # at the origin 0.4 m deep: the vehicle dives at its stern-plane limit for about a
    # minute with z_e of several metres. Adapting through that (lag_theta very wide)
    # winds alpha_hat up to its bound and overshoots by 2 m; the lag schedule keeps it.
    conditions = {'uncertainty.times': [0.0], 'uncertainty.multipliers': [1.0],
                  'current.velocity': [0.1334, 0.0633, 0.0051],
                  'initial.eta': [0.0, 0.0, 0.4, 0.0, 0.0, 0.0]}
    out = {}
    for lag in (0.2, 1e6):
        scenario = load_scenario([os.path.join(METHODS, 'projected_ilos.yaml')], overrides={
            'guidance': {'projected.lag_theta': lag}, 'plant': conditions})
        result = BatchRun(scenario, fast=True).run()
        fields = result.extra['internal_fields']
        out[lag] = (np.max(np.abs(result.extra['internals'][:, fields.index('alpha_hat')])),
                    batch_metrics(result).max_z_e_conv_m)
    assert out[1e6][0] > 0.45 and out[1e6][1] > 1.8     # wound up to the bound
    assert out[0.2][0] < 0.25 and out[0.2][1] < 1.2


class AtDesiredSpeed:
    """A guidance law told that the vehicle moves at u_rd all along (the paper's scaling of
    the adaptive laws), for comparison; everything else is the law's."""

    def __init__(self, law):
        self.law = law

    def __getattr__(self, name):
        return getattr(self.law, name)

    def step(self, errors, frame, dt):
        return self.law.step(errors._replace(u=self.law.gains.u_rd), frame, dt)


def test_no_windup_of_beta_hat_while_the_vehicle_gathers_speed_from_rest():
    # turn120_climb starts at rest on the first leg in a [0.2, 0.2] m/s current: for ~10 s
    # the current sets the vehicle off the path (tan(beta) > 0.5 at 4 s) faster than the
    # rudder, at its limit, can turn it. Adapting at u_rd learns that drift as sideslip;
    # at the surge speed over ground the estimate waits for the speed.
    scenario = load_scenario([os.path.join(SCENARIOS, 'turn120_climb.yaml'),
                              os.path.join(METHODS, 'projected_ilos.yaml')])
    out = {}
    for name in ('ours', 'at u_rd'):
        run = BatchRun(scenario, fast=True)
        if name == 'at u_rd':
            run.guidance = AtDesiredSpeed(run.guidance)
        result = run.run()
        fields = result.extra['internal_fields']
        beta_hat = result.extra['internals'][:, fields.index('beta_hat')]
        out[name] = (beta_hat[np.searchsorted(result.t, 10.0)],
                     batch_metrics(result).line_segments[0]['y_max_m'])
    assert out['ours'][0] < 0.16 and out['at u_rd'][0] > 0.18      # beta_hat at 10 s
    assert out['ours'][1] <= 0.25 < out['at u_rd'][1]               # first leg's steady max


# --- Its targets in batch ---
def scenario_metrics(files, method):
    scenario = load_scenario(files + [method])
    return batch_metrics(BatchRun(scenario, fast=True).run())


# With the paper's circular fillets the target is met on four of the six scenarios (and
# on the lawnmower's survey legs, not on its 0.6 m 'line' inside a U-turn); on
# harsh_model_error the paper's BASMC limit-cycles on the last leg (docs/guidance.md).
CASES = [(name, 'clothoid') for name in ('paper_method1', 'lawnmower', 'turn120_climb',
                                         'strong_current_3d', 'start_off_away',
                                         'harsh_model_error')] + \
        [(name, 'arc') for name in ('paper_method1', 'lawnmower', 'turn120_climb',
                                    'strong_current_3d', 'start_off_away')]


@pytest.mark.parametrize('conditions,transition', CASES)
def test_targets_on_the_scenarios(conditions, transition):
    files = [os.path.join(SCENARIOS, conditions + '.yaml')]
    if transition == 'clothoid':
        files.append(os.path.join(SCENARIOS, 'clothoid.yaml'))
    ours = scenario_metrics(files, os.path.join(METHODS, 'projected_ilos.yaml'))
    method2 = scenario_metrics(files, os.path.join(METHODS, 'method2.yaml'))
    legs = [d for d in ours.line_segments if d['t_to_s'] - d['t_from_s'] >= 5.0]
    assert len(legs) >= 3
    # Steady max |y_e| on every straight leg (steady window >= 5 s) <= 0.25 m.
    assert max(d['y_max_m'] for d in legs) <= 0.25
    assert ours.rms_y_e_conv_m < method2.rms_y_e_conv_m
    assert math.hypot(ours.rms_y_e_conv_m, ours.rms_z_e_conv_m) < \
        math.hypot(method2.rms_y_e_conv_m, method2.rms_z_e_conv_m)
    if conditions == 'paper_method1':
        assert max(d['y_max_m'] for d in ours.line_segments) <= 0.25   # all three legs
        if transition == 'arc':
            assert ours.steady_y_mean_m < 0.05
    if conditions == 'lawnmower':
        # The survey legs: well inside the target.
        assert max(d['y_max_m'] for d in legs) < 0.1


# --- Configuration ---
@pytest.mark.parametrize('key,value,message', [
    ('projected.k4', 0.0, 'projected.k4 must be > 0'),
    ('projected.k3', -0.1, 'projected.k3 must be > 0'),
    ('projected.width_y', 0.0, 'projected.width_y must be > 0'),
    ('projected.lag_psi', -0.3, 'projected.lag_psi must be > 0'),
    ('projected.beta_bound', 0.0, 'projected.beta_bound must be > 0'),
    ('projected.margin', math.nan, 'projected.margin must be finite'),
    ('projected.delta_psi', 'six', 'projected.delta_psi must be a number'),
])
def test_bad_gains_are_named(params, key, value, message):
    with pytest.raises(ConfigError, match=message):
        make_guidance('projected_ilos', dict(params, **{key: value}))


def test_missing_gain_and_scenario_check_are_named(params):
    with pytest.raises(ConfigError, match='missing projected.alpha_bound'):
        make_guidance('projected_ilos',
                      {k: v for k, v in params.items() if k != 'projected.alpha_bound'})
    with pytest.raises(ConfigError, match='guidance.*projected.margin must be > 0'):
        load_scenario([os.path.join(METHODS, 'projected_ilos.yaml')],
                      overrides={'guidance': {'projected.margin': 0.0}})
