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
from auv_common.decoupled_model import decoupled_terms_of, model_coefficients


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
        self.model = model_coefficients(vehicle)
        self.coefficient = mapping.thrust_coefficient     # the model's K, N/(rev/s)^2
        self.window, self.filter_time = float(window), float(filter_time)
        self.gain_min, self.gain_max = float(gain_min), float(gain_max)
        self.settings = (self.coefficient, self.window, self.filter_time, self.gain_min,
                         self.gain_max)
        self.state = INITIAL_STATE

    @property
    def k_hat(self):
        """The estimate of the thrust gain (1 until the regressor has seen thrust)."""
        return self.state[6]

    def update(self, u_r, prop_speed, dt):
        """k_hat after this instant (explicit Euler of the filters, dt > 0; the maths in
        thrust_gain_step)."""
        self.state = thrust_gain_step(self.state, u_r, prop_speed, dt, self.model,
                                      self.settings)
        return self.k_hat


# (started, u_f m/s, drag_f m/s^2, phi_f m/s^2, sum y phi, sum phi^2, k_hat): the filtered
# u_r, F_u u and F_X X_model, the least squares' sums and the estimate.
INITIAL_STATE = (False, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)


def thrust_gain_step(state, u_r, prop_speed, dt, model, settings):
    """One instant of the estimator, floats and plain tuples in and out (a compiled loop
    can run this source): u_r m/s, the previous command's prop_speed rad/s, dt s; model
    the nominal auv_common.decoupled_model.model_coefficients; settings (the model's
    K N/(rev/s)^2, window s, filter_time s, gain_min, gain_max). On the first instant or
    dt <= 0 the filters (re)start at this instant's signals. Returns the new state
    (INITIAL_STATE's layout; k_hat is its last element)."""
    started, u_f, drag_f, phi_f, s_yphi, s_phiphi, k_hat = state
    coefficient, window, filter_time, gain_min, gain_max = settings
    F = decoupled_terms_of(model, u_r, 0.0, 0.0, 0.0, 0.0, 0.0)
    n = propeller.rad_s_to_rev_s(prop_speed)
    drag, phi = F[0] * u_r, F[1] * coefficient * propeller.signed_square(n)
    if not started or dt <= 0.0:
        return True, u_r, drag, phi, s_yphi, s_phiphi, k_hat
    a = min(dt / filter_time, 1.0)
    y = (u_r - u_f) / filter_time - drag_f
    u_f += a * (u_r - u_f)
    drag_f += a * (drag - drag_f)
    phi_f += a * (phi - phi_f)
    forget = math.exp(-dt / window)
    s_yphi = forget * s_yphi + dt * y * phi_f
    s_phiphi = forget * s_phiphi + dt * phi_f ** 2
    # Enough excitation: a model thrust of 0.001 m/s^2 (0.03 N) held for a window.
    if s_phiphi > 1e-6 * window:
        k = s_yphi / s_phiphi
        k_hat = min(max(k, gain_min), gain_max)
    return True, u_f, drag_f, phi_f, s_yphi, s_phiphi, k_hat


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
