"""The registries of the guidance and autopilot laws: every registered law has the
interface its Protocol states, an unknown name is one line naming the registered ones,
and a law of the test's own, registered at run time, flies a scenario in batch through
the registry (the node's and the batch runner's only way to make a law)."""

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import pytest

from auv_batch.batch import BatchRun
from auv_bringup.scenario import load_scenario
from auv_common.params import ConfigError, node_defaults, vehicle_from_parameters
from auv_common.reference import Reference
from auv_common.schema import POSITIVE, build, param
from auv_controller import autopilot
from auv_controller.law_protocol import AutopilotLaw
from auv_guidance import laws
from auv_guidance.ilos import GuidanceOutput, PathFrame, TrackingErrors, reference_from
from auv_guidance.law_protocol import GuidanceGains, GuidanceLaw


@pytest.mark.parametrize('name', laws.LAWS)
def test_every_guidance_law_has_the_interface(name):
    law = laws.make_guidance(name, node_defaults('guidance'))
    assert isinstance(law, GuidanceLaw) and isinstance(law.gains, GuidanceGains)
    assert law.LAW == name and isinstance(laws.REGISTRY[name].gains.from_parameters, object)
    assert all(isinstance(f, str) for f in law.INTERNAL_FIELDS)
    assert law.gains.u_rd == 1.0 and all(d > 0.0 for d in law.look_ahead)
    errors = TrackingErrors(0.0, 2.0, -1.0, 0.0, 0.0, 0.1, 0.0, 1.0)
    out = law.step(errors, PathFrame(0.0, 0.0, 0.0, 0.0), 0.0)
    assert isinstance(out, GuidanceOutput)
    assert len(out.internals) == len(out.internal_rates) == len(law.INTERNAL_FIELDS)
    # left of the path (y_e > 0) it turns right (psi_ed < 0); above (z_e < 0) it dives
    assert out.reference.psi_ed < 0.0 and out.reference.theta_ed < 0.0


@pytest.mark.parametrize('name', autopilot.LAWS)
def test_every_autopilot_law_has_the_interface(name):
    params = node_defaults('autopilot')
    law = autopilot.make_autopilot(name, params, vehicle_from_parameters(params))
    assert isinstance(law, AutopilotLaw) and law.LAW == name
    assert isinstance(law, autopilot.REGISTRY[name].law)
    reference = Reference(u_rd=1.0, theta_ed=0.0, psi_ed=0.2, theta_d=0.0, psi_d=0.2,
                          theta_e=0.0, psi_e=0.0, theta_F=0.0, psi_F=0.0, q_F=0.0, r_F=0.0)
    for k in range(20):   # held for 2 s (the aware law's shaped references ramp up)
        command = law.step(reference, np.zeros(6), np.array([0.8, 0, 0, 0, 0, 0]),
                           0.0 if k == 0 else 0.1)
        assert set(command.internals) == set(law.INTERNAL_FIELDS)
    # slower than u_rd and heading 0.2 rad to the right: thrust, and a yaw moment that way
    assert command.N_tau > 0.0 and command.prop_speed > 0.0


def test_an_unknown_law_is_one_line_naming_the_registered():
    with pytest.raises(ConfigError) as guidance:
        laws.make_guidance('pure_pursuit', node_defaults('guidance'))
    assert str(guidance.value) == ("guidance parameters: law must be one of the registered "
                                   "guidance laws improved_ilos, classic_ilos, "
                                   "projected_ilos; got 'pure_pursuit'")
    params = node_defaults('autopilot')
    with pytest.raises(ConfigError) as control:
        autopilot.make_autopilot('lqr', params, vehicle_from_parameters(params))
    assert str(control.value) == ("autopilot: law must be one of the registered autopilot "
                                  "laws basmc, pid, basmc_aware; got 'lqr'")


# --- A law of the test's own: plain line of sight, no integral action ---
@dataclass(frozen=True)
class PursuitGains:
    u_rd: float = param('desired relative surge speed', 'm/s', key='u_rd', **POSITIVE)
    delta: float = param('pursuit LOS: look-ahead distance Delta', 'm', **POSITIVE)

    @classmethod
    def from_parameters(cls, params, source='guidance parameters'):
        return build(cls, 'pursuit.', params, source)


class PursuitLOS:
    """theta_ed^B = atan(z_e / Delta), psi_ed^B = -atan(y_e / Delta): (8) with
    alpha_hat = beta_hat = 0, stateless."""

    LAW = 'pursuit_los'
    INTERNAL_FIELDS = ('y_e', 'z_e')

    def __init__(self, gains):
        self.gains = gains

    @property
    def look_ahead(self):
        return self.gains.delta, self.gains.delta

    def retune(self, gains):
        self.gains = gains

    def step(self, errors, frame, dt):
        d = self.gains.delta
        theta_ed = math.atan(errors.z_e / d)
        psi_ed = -math.atan(errors.y_e / d)
        theta_ed_dot = d * errors.z_e_dot / (d * d + errors.z_e ** 2)
        psi_ed_dot = -d * errors.y_e_dot / (d * d + errors.y_e ** 2)
        reference = reference_from(self.gains.u_rd, theta_ed, theta_ed_dot, psi_ed,
                                   psi_ed_dot, errors, frame)
        return GuidanceOutput(reference, (errors.y_e, errors.z_e),
                              (errors.y_e_dot, errors.z_e_dot))


@pytest.fixture
def pursuit():
    laws.register('pursuit_los', laws.LawEntry(PursuitGains, PursuitLOS, 'pursuit',
                                               'plain LOS (a test law)'))
    yield
    laws.unregister('pursuit_los')


def test_a_registered_law_flies_a_scenario_in_batch(pursuit):
    assert isinstance(laws.make_guidance('pursuit_los', {'u_rd': 1.0, 'pursuit.delta': 6.0}),
                      GuidanceLaw)
    with pytest.raises(ValueError, match='registered already'):
        laws.register('pursuit_los', laws.REGISTRY['pursuit_los'])
    # the law's section (config/ knows no pursuit.*) is validated as a shipped law's is:
    # by its gains' Specs
    scenario = load_scenario(overrides={
        'path': {'path.waypoints': [0.0, 0.0, 5.0, 80.0, 0.0, 5.0],
                 'path.segment_types': ['line']},
        'plant': {'initial.eta': [0.0, 6.0, 8.0, 0.0, 0.0, 0.0],
                  'current.velocity': [0.0, 0.0, 0.0]},
        'guidance': {'law': 'pursuit_los', 'pursuit.delta': 6.0},
        'runner': {'duration': 200.0}})
    assert scenario.node('guidance')['pursuit.delta'] == 6.0
    run = BatchRun(scenario, fast=True)
    assert isinstance(run.guidance, PursuitLOS)
    result = run.run()
    assert result.complete and result.status == 'complete'
    assert result.extra['internal_fields'] == ('y_e', 'z_e')
    y_e, z_e = result.errors[:, 1], result.errors[:, 2]
    assert abs(y_e[0]) > 4.0 and abs(z_e[0]) > 2.0        # it started off the path
    late = result.t > result.t[-1] - 20.0                  # calm water: no offset is left
    assert np.max(np.abs(y_e[late])) < 0.2 and np.max(np.abs(z_e[late])) < 0.2


def test_a_registered_law_has_its_keys_checked_by_the_scenario_loader(pursuit):
    """A registered law's key is checked by its Spec (a bool or a bound, one line naming
    it); a key no registered law has is still unknown; without the law registered its
    section is unknown too; an unknown law is the guidance check's line."""
    def refused(guidance):
        with pytest.raises(ConfigError) as error:
            load_scenario(overrides={'guidance': guidance})
        return str(error.value)

    assert refused({'law': 'pursuit_los', 'pursuit.delta': 0.0}) == \
        'overrides: guidance.pursuit.delta must be > 0, got 0.0'
    assert refused({'law': 'pursuit_los', 'pursuit.delta': True}) == \
        'overrides: guidance.pursuit.delta must be a number, got True'
    assert refused({'pursuit.gamma': 1.0}).startswith(
        'overrides: guidance.pursuit.gamma: unknown parameter (did you mean pursuit.delta')
    laws.unregister('pursuit_los')
    try:
        assert refused({'pursuit.delta': 6.0}).startswith(
            'overrides: guidance.pursuit.delta: unknown parameter')
        assert refused({'law': 'pursuit_los'}).endswith(
            "law must be one of the registered guidance laws improved_ilos, classic_ilos, "
            "projected_ilos; got 'pursuit_los'")
    finally:
        laws.register('pursuit_los', laws.LawEntry(PursuitGains, PursuitLOS, 'pursuit',
                                                   'plain LOS (a test law)'))


# --- An autopilot law of the test's own: the PID with its surge gains scaled ---
@dataclass(frozen=True)
class StiffGains:
    """The law's own section, stiff.*: how much stiffer its surge loop is than the PID's."""

    factor: float = param('stiff PID: factor on the surge gains kp and ki', **POSITIVE)


def stiff_surge_gains(params, source='autopilot'):
    gains = autopilot.REGISTRY['pid'].gains_from(params, source)
    factor = build(StiffGains, 'stiff.', params, source).factor
    surge = gains.surge
    return dataclasses.replace(gains, surge=dataclasses.replace(
        surge, kp=factor * surge.kp, ki=factor * surge.ki))


@pytest.fixture
def stiff_pid():
    pid = autopilot.REGISTRY['pid']
    autopilot.register('stiff_pid', autopilot.LawEntry(StiffGains, stiff_surge_gains,
                                                       pid.law, 'stiff', 'a test law'))
    yield
    autopilot.unregister('stiff_pid')


def test_a_registered_autopilot_law_flies_in_batch(stiff_pid):
    """Its own section (stiff.factor, unknown to config/) given through the loader, checked
    by its Spec, reaches the law."""
    with pytest.raises(ValueError, match="one of the package's"):
        autopilot.unregister('pid')
    with pytest.raises(ConfigError) as error:
        load_scenario(overrides={'autopilot': {'law': 'stiff_pid', 'stiff.factor': -2.0}})
    assert str(error.value) == 'overrides: autopilot.stiff.factor must be > 0, got -2.0'
    surge_error = {}
    for law, own in (('pid', {}), ('stiff_pid', {'stiff.factor': 2.0})):
        scenario = load_scenario(overrides={'autopilot': {'law': law, **own},
                                            'runner': {'duration': 40.0}})
        run = BatchRun(scenario, fast=True)
        assert run.autopilot.gains.surge.kp == (
            2.0 if law == 'stiff_pid' else 1.0) * scenario.node('autopilot')['pid.surge.kp']
        result = run.run()
        assert result.status == 'duration'
        late = result.t > 20.0
        surge_error[law] = np.mean(np.abs(result.nu_r[late, 0] - 1.0))
    # the same law and the same run but for the surge gains: it tracks u_rd closer
    assert surge_error['stiff_pid'] < 0.9 * surge_error['pid']
