"""An adaptive thrust map (`actuators.thrust_adaptation`): the propeller's thrust gain
estimated from the surge motion, for any law. Pure Python, no ROS.

The mapping's propeller law is X = K n|n| (auv_common.propeller, K = K_T rho D^4 of the
nominal vehicle). A plant whose propeller gives k times that thrust multiplies the
surge loop's gain by k: the paper's BASMC cycles the propeller between 0 and full rpm at
k = 6 on the paper's scenario. The estimator fits k in the surge equation of the
decoupled model (3),

    u' = F_u(u) u + k F_X X_model(n),      X_model(n) = K n|n|,

by least squares with exponential forgetting (time constant `window`, s), on signals
that one first-order filter (time constant `filter_time`, s) has passed, so that no
derivative of u_r is taken:

    y = s/(tau s + 1) u - 1/(tau s + 1) F_u u,     phi = 1/(tau s + 1) F_X X_model(n)
    k_hat = sum(y phi) / sum(phi^2),  clipped to [gain_min, gain_max]

n is the propeller speed of the previous command (the plant's propeller follows it
within its rate limit). Until the regressor has seen thrust (sum(phi^2) below a floor)
k_hat stays at 1. The map then asks the propeller for n = sqrt(X / (k_hat K)), and its
thrust limits are those of k_hat K: the law sees the plant's thrust, not the model's.
What else the surge equation of the plant holds (the turn's X_vr v r, a drag unlike the
model's) enters k_hat as well: it is the effective gain of the thrust at the present
speed, and the forgetting lets it follow.
"""

import math

from auv_common import propeller
from auv_common.decoupled_model import decoupled_terms


class ThrustGainEstimator:
    """k_hat of the propeller's thrust against the model's; `update(u_r, prop_speed,
    dt)` takes one instant (u_r m/s, the previous command's prop_speed rad/s, dt s)."""

    def __init__(self, vehicle, mapping, window, filter_time, gain_min, gain_max):
        for name, value in (('thrust_adaptation_window', window),
                            ('thrust_filter_time', filter_time),
                            ('thrust_gain_min', gain_min), ('thrust_gain_max', gain_max)):
            if isinstance(value, bool) or not (isinstance(value, (int, float))
                                               and math.isfinite(value) and value > 0.0):
                raise ValueError(f'actuators.{name} must be a finite number > 0, got '
                                 f'{value!r}')
        if not gain_min <= 1.0 <= gain_max:
            raise ValueError(f'actuators.thrust_gain_min <= 1 <= actuators.thrust_gain_max '
                             f'needed (1: the model), got {gain_min}, {gain_max}')
        self.vehicle = vehicle
        self.coefficient = mapping.thrust_coefficient     # the model's K, N/(rev/s)^2
        self.window, self.filter_time = float(window), float(filter_time)
        self.gain_min, self.gain_max = float(gain_min), float(gain_max)
        self.u_f = None             # filtered u_r, m/s
        self.drag_f = 0.0           # filtered F_u u, m/s^2
        self.phi_f = 0.0            # filtered F_X X_model, m/s^2
        self.s_yphi = 0.0
        self.s_phiphi = 0.0
        self.k_hat = 1.0

    def update(self, u_r, prop_speed, dt):
        """k_hat after this instant (explicit Euler of the filters, dt > 0)."""
        f = decoupled_terms(self.vehicle, (u_r, 0.0, 0.0, 0.0, 0.0, 0.0))
        n = propeller.rad_s_to_rev_s(prop_speed)
        drag, phi = f.F_u * u_r, f.F_X * self.coefficient * propeller.signed_square(n)
        if self.u_f is None or dt <= 0.0:
            self.u_f, self.drag_f, self.phi_f = u_r, drag, phi
            return self.k_hat
        a = min(dt / self.filter_time, 1.0)
        y = (u_r - self.u_f) / self.filter_time - self.drag_f
        self.u_f += a * (u_r - self.u_f)
        self.drag_f += a * (drag - self.drag_f)
        self.phi_f += a * (phi - self.phi_f)
        forget = math.exp(-dt / self.window)
        self.s_yphi = forget * self.s_yphi + dt * y * self.phi_f
        self.s_phiphi = forget * self.s_phiphi + dt * self.phi_f ** 2
        # Enough excitation: a model thrust of 0.001 m/s^2 (0.03 N) held for a window.
        if self.s_phiphi > 1e-6 * self.window:
            k = self.s_yphi / self.s_phiphi
            self.k_hat = min(max(k, self.gain_min), self.gain_max)
        return self.k_hat


class AdaptiveThrustLaw:
    """A law (BASMC, AwareBASMC, PIDAutopilot) whose mapping's thrust gain is k_hat:
    the same `step`, `retune`, `gains`, `mapping`, LAW and INTERNAL_FIELDS as the law."""

    def __init__(self, law, estimator):
        self.law = law
        self.estimator = estimator
        self.LAW = law.LAW
        self.INTERNAL_FIELDS = law.INTERNAL_FIELDS
        self._prop_speed = None     # the previous command's propeller speed, rad/s

    @property
    def gains(self):
        return self.law.gains

    @property
    def mapping(self):
        return self.law.mapping

    @property
    def thrust_gain(self):
        return self.estimator.k_hat

    def retune(self, gains, mapping):
        """The law's retune; the estimate is kept and applied to the new mapping."""
        self.law.retune(gains, mapping)

    def step(self, reference, eta, nu_r, dt):
        """The law's command with the mapping's thrust gain k_hat of this instant."""
        if self._prop_speed is not None:
            self.estimator.update(float(nu_r[0]), self._prop_speed, dt)
        elif dt == 0.0:
            self.estimator.update(float(nu_r[0]), 0.0, 0.0)
        self.law.mapping.thrust_coefficient = self.estimator.k_hat * self.estimator.coefficient
        command = self.law.step(reference, eta, nu_r, dt)
        self._prop_speed = command.prop_speed
        return command
