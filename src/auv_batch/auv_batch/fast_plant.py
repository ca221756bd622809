"""The plant's RK4 period compiled with numba, for batch runs (no ROS).

`FastPlant` is auv_dynamics.plant.Plant with `integrate` (the RK4 substeps of one
control period) replaced by a numba-compiled loop over the SAME right-hand side
(auv_common.vehicle_model.coupled_rhs and its generalized_force, compiled from their
source as they are): the arithmetic is the same, so a FastPlant trajectory equals the
Plant's (a test holds it to 1e-9 over the paper scenario). The stage inputs of a period
(the actuator slew) are the Plant's `actuator_stage_input` compiled from its code too
(with the propeller law's signed_square); the current, the uncertainty schedule and the
checks stay the Plant's Python code. The decoupled model falls back to the Plant's
Python loop.

Compiled with cache=True by auv_batch.compile_source.compiled: the first process
compiles (see docs/batch.md for the time), later ones load the cache from __pycache__;
a cached entry is never taken for code that changed below it (its name carries the
fingerprint of everything it calls).
"""

import math

import numpy as np

from auv_batch.compile_source import compiled
from auv_common.vehicle_model import THETA_LIMIT, check_pitch, coupled_rhs
from auv_dynamics.plant import Plant, actuator_stage_input


def _actuator_stages(act0, target, rates, gains, vc0, ac, h, n):
    """The (2 n + 1, 12) stage inputs of n substeps of h: at tau = 0, then for substep i
    at i h + h/2 and i h + h (Plant.integrate's stage times)."""
    stages = np.empty((2 * n + 1, 12))
    half = 0.5 * h
    stages[0] = np.array(actuator_stage_input(0.0, act0, target, rates, gains, vc0, ac))
    for i in range(n):
        tau0 = i * h
        stages[2 * i + 1] = np.array(actuator_stage_input(tau0 + half, act0, target, rates,
                                                          gains, vc0, ac))
        stages[2 * i + 2] = np.array(actuator_stage_input(tau0 + h, act0, target, rates,
                                                          gains, vc0, ac))
    return stages


def _stage_rhs(x, c, s):
    return coupled_rhs(x, c, s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7], s[8], s[9],
                       s[10], s[11])


def _rk4_substeps(x, c, stages, h, n):
    """n RK4 substeps of x (float64[12]) with coefficients c (coupled_coefficients) and
    the rhs inputs stages[2 i], stages[2 i + 1], stages[2 i + 2] at the start, middle
    and end of substep i: Plant.integrate's arithmetic in its order. Returns
    (x, i_bad): i_bad = -1, else the substep after which the pitch is beyond
    THETA_LIMIT or the state non-finite (x is then that state)."""
    half = 0.5 * h
    h6 = h / 6.0
    x = x.copy()
    xs = np.empty(12)
    for i in range(n):
        s0, s1, s2 = stages[2 * i], stages[2 * i + 1], stages[2 * i + 2]
        k1 = _stage_rhs(x, c, s0)
        for j in range(12):
            xs[j] = x[j] + half * k1[j]
        k2 = _stage_rhs(xs, c, s1)
        for j in range(12):
            xs[j] = x[j] + half * k2[j]
        k3 = _stage_rhs(xs, c, s1)
        for j in range(12):
            xs[j] = x[j] + h * k3[j]
        k4 = _stage_rhs(xs, c, s2)
        for j in range(12):
            x[j] = x[j] + h6 * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j])
        total = 0.0
        for j in range(12):
            total += x[j]
        if not abs(x[4]) < THETA_LIMIT or not math.isfinite(total):
            return x, i
    return x, -1


# Compiled from their source with everything they call (auv_batch.compile_source): the
# model's rhs and generalized force, the plant's stage inputs with the actuator slew and
# the propeller law; a change in any of them compiles anew (a fingerprinted cache entry).
actuator_stages = compiled(_actuator_stages)
rk4_substeps = compiled(_rk4_substeps)


class FastPlant(Plant):
    """Plant whose coupled-model RK4 runs compiled (same results, see the module)."""

    def integrate(self, x, t_k, inputs):
        if self.config.model != 'coupled':
            return super().integrate(x, t_k, inputs)
        kernel = rk4_substeps
        h, half, n = self.h, 0.5 * self.h, self.n_sub
        # the stage times of Plant.integrate: tau0 = i h, tau0 + h/2, tau0 + h
        if inputs.wrench is None:
            stages = actuator_stages(inputs.act0, inputs.target, inputs.rates, inputs.gains,
                                     inputs.vc0, inputs.ac, h, n)
        else:
            stages = np.empty((2 * n + 1, 12))
            stages[0] = inputs(0.0)
            for i in range(n):
                stages[2 * i + 1] = inputs(i * h + half)
                stages[2 * i + 2] = inputs(i * h + h)
        if self.schedule.constant_over(t_k, t_k + (n - 1) * h):
            coeffs = [self.model_for(self.schedule(t_k))[1]] * n
        else:
            coeffs = [self.model_for(self.schedule(t_k + i * h))[1] for i in range(n)]
        state = np.array(x, dtype=float)
        i = 0
        while i < n:
            # a run of substeps with the same coefficients goes in one kernel call
            j = i + 1
            while j < n and coeffs[j] is coeffs[i]:
                j += 1
            state, bad = kernel(state, coeffs[i], stages[2 * i:2 * j + 1], h, j - i)
            if bad >= 0:
                check_pitch(state[4])
                raise FloatingPointError(f'plant state became non-finite at t = '
                                         f'{t_k + (i + bad) * h + h} s')
            i = j
        return state.tolist()
