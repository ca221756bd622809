"""The nodes' step objects (PathStep, GuidanceStep, AutopilotStep): the end of the
mission's behaviour is theirs (the loiter retune, the STOP), and the batch runner
holds no copy of the nodes' per-instant logic (it calls the same objects)."""

import ast
import inspect

import pytest

from auv_batch import batch
from auv_common.mission import MissionEnd
from auv_common.params import node_defaults, vehicle_from_parameters
from auv_common.reference import Reference
from auv_controller.autopilot import make_autopilot
from auv_controller.autopilot_step import AutopilotStep
from auv_controller.command import STOP
from auv_guidance.guidance_step import GuidanceStep
from auv_guidance.laws import make_guidance

ETA = (0.0, 2.0, 5.0, 0.0, 0.0, 0.0)
NU = (1.0, 0.0, 0.0, 0.0, 0.0, 0.0)
TARGET = ((0.0, 0.0, 5.0), 0.0, 0.0, 1.0, 0.0, 0.0)   # P_P, theta_F, psi_F, u_F, q_F, r_F
PERIOD_NS = 100_000_000


def guidance_step(behaviour):
    params = node_defaults('guidance')
    end = MissionEnd(behaviour, 20.0, 0.6)
    return GuidanceStep(make_guidance('improved_ilos', params), end, 0.1)


def test_the_guidance_step_retunes_to_the_loiter_speed_after_the_end():
    step = guidance_step('loiter')
    speeds = []
    for k in range(4):
        if k == 1:
            step.complete_at(k * PERIOD_NS)      # path/complete stamped t_1
        out, los, loiter = step.step(k * PERIOD_NS, 0.0 if k == 0 else 0.1, ETA, NU, NU,
                                     TARGET)
        speeds.append((out.reference.u_rd, loiter))
    assert speeds == [(1.0, False), (1.0, False), (0.6, True), (0.6, False)]
    # a parameter change while loitering keeps the loiter speed
    step.retune(make_guidance('improved_ilos', dict(node_defaults('guidance'),
                                                    u_rd=1.4)).gains)
    assert step.law.gains.u_rd == 0.6
    # the LOS point of (8): (x_e + Delta_psi, -beta_c, alpha_c) in {SF} (here NED, about
    # the target at depth 5 m), beta_c = Delta_psi beta_hat, alpha_c = Delta_theta alpha_hat
    g, (alpha_hat, beta_hat) = step.law.gains, out.internals[:2]
    assert beta_hat > 0.0   # 2 m to the right of the path: beta_hat has adapted
    assert los == pytest.approx((g.delta_psi, -g.delta_psi * beta_hat,
                                 5.0 + g.delta_theta * alpha_hat))


def test_the_guidance_step_keeps_its_speed_with_the_stop_behaviour():
    step = guidance_step('stop')
    step.complete_at(0)
    out, _, loiter = step.step(PERIOD_NS, 0.1, ETA, NU, NU, TARGET)
    assert out.reference.u_rd == 1.0 and not loiter


@pytest.mark.parametrize('behaviour', ('stop', 'loiter'))
def test_the_autopilot_step_stops_after_the_end_with_the_stop_behaviour(behaviour):
    params = node_defaults('autopilot')
    law = make_autopilot('basmc', params, vehicle_from_parameters(params))
    step = AutopilotStep(law, MissionEnd(behaviour, 20.0, 0.6))
    reference = Reference(u_rd=1.0, theta_ed=0.0, psi_ed=0.2, theta_d=0.0, psi_d=0.2,
                          theta_e=0.0, psi_e=0.0, theta_F=0.0, psi_F=0.0, q_F=0.0, r_F=0.0)
    before = step.step(0, 0.0, reference, ETA, NU, NU)
    step.complete_at(0)
    assert step.switch(PERIOD_NS) and not step.switch(2 * PERIOD_NS)
    after = step.step(PERIOD_NS, 0.1, reference, ETA, NU, NU)
    assert before.prop_speed > 0.0
    assert (after is STOP) == (behaviour == 'stop') and step.stopped == (behaviour == 'stop')


def test_the_batch_runner_holds_no_node_logic():
    """batch.py makes its laws through the registries and calls the three steps; the
    end behaviour's and the inputs' conditioning names appear only in the steps."""
    source = inspect.getsource(batch)
    names = {n.id for n in ast.walk(ast.parse(source)) if isinstance(n, ast.Name)} | {
        a.name for n in ast.walk(ast.parse(source)) if isinstance(n, ast.ImportFrom)
        for a in n.names}
    for node_logic in ('with_speed', 'STOP', 'EndSwitch', 'guidance_inputs', 'condition',
                       'StepLimit', 'los_point'):
        assert node_logic not in names, node_logic
    for step in ('PathStep', 'GuidanceStep', 'AutopilotStep', 'make_guidance',
                 'make_autopilot'):
        assert step in names, step
