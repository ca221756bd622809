"""Writes tests/data/law_kernels.json.gz: each law class's inputs and outputs over a closed
loop on the decoupled model (3) (autopilot laws, one with the adaptive thrust map) or an
open sequence of errors (the projected, improved and classic ILOS), with a retune in the
middle. tests/test_law_kernels.py drives each law's pure kernel function over the same
inputs and expects the same numbers.

The file was made from the law classes as they were before the kernels existed (the
classes then did the maths themselves; auv_controller and auv_common of commit 0e141da),
so the test holds the kernels to that code, not to themselves; the classes of today
write the same file. Run from the repository: `python tests/data/record_law_kernels.py`.
"""

import gzip
import json
import math
import os

import numpy as np

from auv_common.decoupled_model import decoupled_acceleration
from auv_common.params import merge_parameter_files, parameters_for, vehicle_from_parameters
from auv_common.reference import Reference
from auv_controller.autopilot import make_autopilot, law_entry
from auv_guidance.ilos import (ClassicILOS, ClassicILOSGains, ImprovedILOS, ImprovedILOSGains,
                               PathFrame, TrackingErrors)
from auv_guidance.projected_ilos import ProjectedILOS, ProjectedILOSGains

HERE = os.path.dirname(os.path.abspath(__file__))
CONFIG = os.path.join(os.path.dirname(os.path.dirname(HERE)), 'config')
STEPS = 300
RETUNE_AT = 170

# The autopilot runs: (name, law, parameter overrides, overrides of the retune).
AUTOPILOT_RUNS = (
    ('basmc', 'basmc', {}, {'basmc.k10': 1.5, 'basmc.diff_limit': 0.8}),
    ('basmc_field', 'basmc', {'basmc.layer_u': 0.05, 'basmc.layer_r': 0.02,
                              'basmc.layer_q': 0.02, 'basmc.reference_time_constant': 0.4},
     {'basmc.reference_time_constant': 0.2, 'basmc.layer_r': 0.03}),
    ('basmc_aware', 'basmc_aware', {}, {'basmc_aware.k10': 1.7,
                                        'basmc_aware.filter_frequency': 1.5}),
    ('pid', 'pid', {'actuators.reverse_thrust': True},
     {'pid.yaw.kp': 6.0, 'pid.surge.i_max': 0.5}),
    ('basmc_thrust', 'basmc', {'actuators.thrust_adaptation': True,
                               'actuators.thrust_adaptation_window': 5.0},
     {'basmc.k6': 1.5}),
)


def autopilot_parameters(overrides):
    files = [f'{CONFIG}/remus100.yaml', f'{CONFIG}/run.yaml', f'{CONFIG}/autopilot.yaml']
    params = parameters_for('autopilot', merge_parameter_files(files))
    params.update(overrides)
    return params


def reference_at(k, t):
    """A reference with a segment switch (a jump of q_F, r_F, psi_ed) at k = 120 and a
    long, hard turn (the fins at their limits) from k = 200 to 230."""
    switch = 1.0 if k >= 120 else 0.0
    hard = 1.0 if 200 <= k < 230 else 0.0
    u_rd = 1.0 + 0.2 * math.sin(0.05 * t)
    psi_ed = -0.2 * math.cos(0.3 * t) - 0.4 * switch - 1.2 * hard
    theta_ed = 0.1 * math.sin(0.2 * t) + 0.6 * hard
    return Reference(
        u_rd=u_rd, theta_ed=theta_ed, psi_ed=psi_ed, theta_d=0.05 + theta_ed,
        psi_d=0.3 + psi_ed, theta_e=0.02 * math.sin(0.4 * t), psi_e=0.03 * math.cos(0.5 * t),
        theta_F=0.05 - 0.1 * switch, psi_F=0.3, q_F=0.01 * switch, r_F=-0.02 * switch,
        u_rd_dot=0.01 * math.cos(0.05 * t), theta_ed_dot=0.02 * math.cos(0.2 * t),
        psi_ed_dot=0.06 * math.sin(0.3 * t), theta_d_dot=0.02 * math.cos(0.2 * t),
        psi_d_dot=0.06 * math.sin(0.3 * t))


def record_autopilot(law, overrides, retune):
    params = autopilot_parameters(overrides)
    vehicle = vehicle_from_parameters(params)
    ctl = make_autopilot(law, params, vehicle)
    dt = params['control_period']
    nu_r = np.array([0.3, 0.01, -0.01, 0.0, 0.0, 0.0])
    theta, psi = 0.02, 0.1
    steps = []
    for k in range(STEPS):
        step_dt = 0.0 if k == 0 else dt
        if k == RETUNE_AT:
            entry = law_entry(law)
            ctl.retune(entry.gains_from(dict(params, **retune)), ctl.mapping)
        ref = reference_at(k, k * dt)
        eta = np.array([k * 0.1, 0.0, 5.0, 0.01, theta, psi])
        cmd = ctl.step(ref, eta, nu_r, step_dt)
        thrust_gain = getattr(ctl, 'thrust_gain', 1.0)
        steps.append({
            'dt': step_dt, 'reference': list(ref), 'eta': eta.tolist(),
            'nu_r': nu_r.tolist(),
            'command': [cmd.X_tau, cmd.M_tau, cmd.N_tau, cmd.prop_speed, cmd.stern_plane,
                        cmd.rudder],
            'internals': [cmd.internals[name] for name in ctl.INTERNAL_FIELDS],
            'thrust_gain': thrust_gain})
        acc = decoupled_acceleration(vehicle, nu_r, 0.0, theta, cmd.X_tau, cmd.M_tau,
                                     cmd.N_tau, [0.02, 0, 0, 0, 0.01, -0.01])
        theta += dt * nu_r[4]
        psi += dt * nu_r[5] / math.cos(theta)
        nu_r = nu_r + dt * acc
    return {'law': law, 'parameters': params, 'retune_at': RETUNE_AT, 'retune': retune,
            'steps': steps}


PROJECTED = {'u_rd': 1.0, 'k3': 0.05, 'k4': 0.08, 'delta_theta': 6.0, 'delta_psi': 6.0,
             'width_z': 2.0, 'width_y': 2.0, 'lag_theta': 0.3, 'lag_psi': 0.3,
             'alpha_bound': 0.1, 'beta_bound': 0.15, 'margin': 0.05}
IMPROVED = {'u_rd': 1.0, 'k3': 0.02, 'k4': 0.05, 'delta_theta': 6.0, 'delta_psi': 6.0,
            'delta_z': 2.0, 'delta_y': 2.0}
CLASSIC = {'u_rd': 1.0, 'delta_y': 6.0, 'delta_z': 6.0, 'sigma_y': 0.25, 'sigma_z': 0.25}


GUIDANCE_RUNS = {
    'projected_ilos': (ProjectedILOS, ProjectedILOSGains, PROJECTED,
                       dict(PROJECTED, beta_bound=0.08, k4=0.2), (0.02, -0.1)),
    'improved_ilos': (ImprovedILOS, ImprovedILOSGains, IMPROVED,
                      dict(IMPROVED, k4=0.1, delta_y=3.0), (0.02, -0.1)),
    'classic_ilos': (ClassicILOS, ClassicILOSGains, CLASSIC,
                     dict(CLASSIC, sigma_y=0.5), (0.5, -0.3)),
}


def record_guidance(law_class, gains_class, gains, retune, initial):
    law = law_class(gains_class(**gains), *initial)
    steps = []
    for k in range(STEPS):
        t, dt = 0.1 * k, 0.0 if k == 0 else 0.1
        if k == RETUNE_AT:
            law.retune(gains_class(**retune))
        errors = TrackingErrors(x_e=-0.5 + 0.01 * k, y_e=4.0 * math.cos(0.03 * t),
                                z_e=-2.0 * math.sin(0.05 * t), theta_e=0.1 * math.sin(0.1 * t),
                                psi_e=0.2 * math.cos(0.07 * t),
                                y_e_dot=-0.12 * math.sin(0.03 * t),
                                z_e_dot=-0.1 * math.cos(0.05 * t),
                                u=-0.1 + 0.01 * k if k < 100 else 1.0)
        frame = PathFrame(theta_F=0.1 * math.sin(0.01 * t), psi_F=0.5, q_F=0.001,
                          r_F=0.02 if k >= 120 else 0.0)
        out = law.step(errors, frame, dt)
        steps.append({'dt': dt, 'errors': list(errors), 'frame': list(frame),
                      'reference': list(out.reference), 'internals': list(out.internals),
                      'internal_rates': list(out.internal_rates)})
    return {'gains': gains, 'initial': list(initial), 'retune_at': RETUNE_AT,
            'retune': retune, 'steps': steps}


def main():
    data = {name: record_autopilot(law, overrides, retune)
            for name, law, overrides, retune in AUTOPILOT_RUNS}
    for name, run in GUIDANCE_RUNS.items():
        data[name] = record_guidance(*run)
    with gzip.open(os.path.join(HERE, 'law_kernels.json.gz'), 'wt') as out:
        json.dump(data, out)


if __name__ == '__main__':
    main()
