"""The guidance laws on a kinematic loop (no ROS, no vehicle dynamics).

The loop is the error model (5) on a straight level path (theta_F = psi_F = q_F = r_F = 0,
x_e held at 0) with an ideal attitude response and u_r = u_rd, k_u = k_y = 1:

    y_e_dot = u_r cos(theta_e^B) (sin(psi_e^B) + tan(beta) cos(psi_e^B))
    z_e_dot = -u_r (sin(theta_e^B) + tan(alpha) cos(theta_e^B))

(exact kinematics of a velocity at sideslip beta and attack alpha; (5) writes tan as the
angle). At each instant t_k the law steps with the errors, their measured rates and the
surge speed over ground u = u_r; the attitude then takes the commanded theta_ed^B,
psi_ed^B at once and holds it over [t_k, t_k+1], through which the errors are
integrated by explicit Euler.

Plain LOS (no integral action) leaves y_e = Delta_psi tan(beta), z_e = -Delta_theta tan(alpha).
The improved ILOS started with an estimate error beyond atan(Delta_y/Delta_psi) from outside
its boundary layer stays at that offset (the false equilibrium, LOCK_BETA_HAT below); the
projected ILOS does not.

`python -m auv_guidance.kinematic_loop` prints the steady errors and overshoots of each law
with the gains of config/guidance.yaml.
"""

import argparse
import inspect
import math
import sys
from dataclasses import dataclass

import numpy as np

from auv_common.cli import description
from auv_common.params import node_defaults
from auv_guidance.ilos import PathFrame, TrackingErrors
from auv_guidance.laws import LAWS, law_entry, make_guidance

LEVEL_PATH = PathFrame(theta_F=0.0, psi_F=0.0, q_F=0.0, r_F=0.0)


def error_rates(theta_e, psi_e, u_r, alpha, beta):
    """(y_e_dot, z_e_dot) of the loop's plant, m/s (see the module docstring)."""
    y_dot = u_r * math.cos(theta_e) * (math.sin(psi_e) + math.tan(beta) * math.cos(psi_e))
    z_dot = -u_r * (math.sin(theta_e) + math.tan(alpha) * math.cos(theta_e))
    return y_dot, z_dot


@dataclass
class LoopRun:
    """Histories of one run, one row per instant t_k."""

    t: np.ndarray
    y_e: np.ndarray
    z_e: np.ndarray
    theta_ed: np.ndarray
    psi_ed: np.ndarray
    theta_ed_dot: np.ndarray
    psi_ed_dot: np.ndarray
    internals: dict  # field name -> array

    def overshoot(self, axis):
        """How far the error crossed to the other side of the path after starting on one
        side, m (0 if it never crossed; the run must start off the path)."""
        e = self.y_e if axis == 'y' else self.z_e
        if e[0] == 0.0:
            raise ValueError(f'overshoot of {axis}_e needs a run that starts off the path')
        return max(0.0, float(np.max(-math.copysign(1.0, e[0]) * e)))

    def final(self, axis):
        """The error at the last instant, m."""
        return float((self.y_e if axis == 'y' else self.z_e)[-1])


def simulate(guidance, alpha, beta, y0=0.0, z0=0.0, duration=400.0, dt=0.1):
    """Run `guidance` (a GuidanceLaw, auv_guidance.law_protocol) on the loop; returns a
    LoopRun.

    alpha, beta: constant attack and sideslip angles, rad; y0, z0: initial errors, m;
    duration, dt: s. The vehicle starts level and on the path heading.
    """
    if not (dt > 0.0 and duration > 0.0):
        raise ValueError(f'dt and duration must be > 0, got dt={dt}, duration={duration}')
    u_r = guidance.gains.u_rd
    steps = int(round(duration / dt)) + 1
    rows = {name: np.empty(steps) for name in
            ('t', 'y_e', 'z_e', 'theta_ed', 'psi_ed', 'theta_ed_dot', 'psi_ed_dot')}
    internals = {name: np.empty(steps) for name in guidance.INTERNAL_FIELDS}
    y, z, theta_e, psi_e = float(y0), float(z0), 0.0, 0.0
    for k in range(steps):
        y_dot, z_dot = error_rates(theta_e, psi_e, u_r, alpha, beta)
        out = guidance.step(TrackingErrors(0.0, y, z, theta_e, psi_e, y_dot, z_dot, u_r),
                            LEVEL_PATH, 0.0 if k == 0 else dt)
        ref = out.reference
        for name, value in (('t', k * dt), ('y_e', y), ('z_e', z),
                            ('theta_ed', ref.theta_ed), ('psi_ed', ref.psi_ed),
                            ('theta_ed_dot', ref.theta_ed_dot),
                            ('psi_ed_dot', ref.psi_ed_dot)):
            rows[name][k] = value
        for name, value in zip(guidance.INTERNAL_FIELDS, out.internals):
            internals[name][k] = value
        theta_e, psi_e = ref.theta_ed, ref.psi_ed  # ideal attitude response
        y_dot, z_dot = error_rates(theta_e, psi_e, u_r, alpha, beta)
        y += dt * y_dot
        z += dt * z_dot
    return LoopRun(internals=internals, **rows)


def default_parameters():
    """The guidance node's parameters from the installed config/ (guidance.yaml, and u_rd
    of run.yaml's /**)."""
    return node_defaults('guidance')


# The figures' scenario: sideslip of a 0.2 m/s cross current at 1 m/s, a small attack.
ALPHA = 0.05
BETA = 0.2
OFFSET = 10.0
# An initial beta_hat whose error tan(BETA) - LOCK_BETA_HAT = 0.353 exceeds
# Delta_y/Delta_psi = 1/3 (the paper's gains): plain LOS settles at 6 x 0.353 = 2.12 m,
# outside the 2 m layer.
LOCK_BETA_HAT = -0.15


def with_estimates(law, params, alpha_hat=0.0, beta_hat=0.0):
    """The registered law `law` with its gains from `params` and initial estimates
    alpha_hat, beta_hat (a law that adapts them: the improved or projected ILOS)."""
    entry = law_entry(law)
    if not {'alpha_hat', 'beta_hat'} <= set(inspect.signature(entry.law).parameters):
        raise ValueError(f'{law!r} has no initial estimates alpha_hat, beta_hat')
    return entry.law(entry.gains.from_parameters(params), alpha_hat=alpha_hat,
                     beta_hat=beta_hat)


def figures(params=None, alpha=ALPHA, beta=BETA, offset=OFFSET):
    """{case: {quantity: value}} of the printed table (steady errors, overshoots)."""
    params = dict(default_parameters() if params is None else params)
    plain = dict(params, **{'improved.k3': 0.0, 'improved.k4': 0.0})
    out = {}
    run = simulate(make_guidance('improved_ilos', plain), alpha, beta)
    out['plain LOS'] = {'y_final': run.final('y'), 'z_final': run.final('z'),
                        'y_expected': params['improved.delta_psi'] * math.tan(beta),
                        'z_expected': -params['improved.delta_theta'] * math.tan(alpha)}
    for law in LAWS:
        for sign in (1.0, -1.0):
            run = simulate(make_guidance(law, params), alpha, beta,
                           y0=sign * offset, z0=sign * offset)
            out[f'{law} from {sign * offset:+.0f} m'] = {
                'y_final': run.final('y'), 'z_final': run.final('z'),
                'y_overshoot': run.overshoot('y'), 'z_overshoot': run.overshoot('z')}
    for law in ('improved_ilos', 'projected_ilos'):
        run = simulate(with_estimates(law, params, beta_hat=LOCK_BETA_HAT), alpha, beta,
                       y0=offset)
        out[f'{law}, beta_hat(0) = {LOCK_BETA_HAT}'] = {
            'y_final': run.final('y'), 'beta_hat_final': run.internals['beta_hat'][-1]}
    return out


def main(argv=None):
    """Print the figures."""
    parser = argparse.ArgumentParser(prog='python -m auv_guidance.kinematic_loop',
                                     description=description(__doc__),
                                     epilog='No options: it prints the figures of '
                                            'docs/guidance.md, "Kinematic loop figures".')
    parser.parse_args(argv)
    print(f'kinematic loop: straight level path, alpha = {ALPHA} rad, beta = {BETA} rad, '
          f'u_r = u_rd, 400 s at dt = 0.1 s (config/guidance.yaml gains)')
    for case, values in figures().items():
        text = ', '.join(f'{k} = {v:+.4f}' + ('' if k.startswith('beta_hat') else ' m')
                         for k, v in values.items())
        print(f'  {case:36s} {text}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
