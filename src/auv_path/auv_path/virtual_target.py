"""The virtual target of docs/method.md (7): a point P of the path at arc length s moving with
u_F = u_r cos(psi_e^B) cos(theta_e^B) + k2 x_e + d_x_hat, with d_x_hat' = k1 x_e.

Pure Python, no ROS. Discrete time follows the lockstep protocol: `step(eta, nu_r, dt)`
FIRST advances s and d_x_hat by dt with the derivatives of the previous call (explicit
Euler), THEN evaluates the frame {SF} at the new s, the errors of the vehicle and this
instant's u_F and derivatives.

Ends of the path: s is kept in [0, L].
- At s = 0 with the law asking for u_F < 0 (vehicle behind the start) the target waits:
  its speed is 0, and d_x_hat is frozen (not integrated) while it waits, since x_e is
  then not driven by the law and integrating it would only wind the estimate up.
- When s reaches L the target stops for good: `complete` becomes true and stays, u_F is
  0 and d_x_hat frozen from then on; unless the path is a loop from `loop_from` (the
  loiter circle, auv_path.loiter): then s goes round from loop_from again, never complete.
The reported u_F (and q_F, r_F) is the target's actual speed ds/dt, the clamped value.
`complete` here is the target's: it is at the end. Whether the path is complete (the
vehicle at the end, target.end_band) is auv_path.mission_target's decision; `end_report`
is its wording.
"""

import math
from typing import NamedTuple

import numpy as np

from auv_path.error_model import error_rates, tracking_errors

START_MODES = ('path_start', 'nearest')


class TargetOutput(NamedTuple):
    """One instant of the virtual target (SI units, rad).

    position: P_P (NED, m); theta_F, psi_F: {SF} attitude; q_F, r_F: {SF} rates (rad/s);
    u_F: target speed ds/dt (m/s); s: arc length (m); d_x_hat: estimate of (7) (m/s);
    errors: (x_e, y_e, z_e, theta_e, psi_e) of docs/method.md §2; segment: path segment
    index; complete: the target has reached the end of the path; u_F_law: the speed that
    (7) asks for before clamping at the ends; d_x_hat_rate: the rate used for the next
    step (k1 x_e, or 0 while clamped); path_length: L (m).
    """

    position: np.ndarray
    theta_F: float
    psi_F: float
    q_F: float
    r_F: float
    u_F: float
    s: float
    d_x_hat: float
    errors: tuple
    segment: int
    complete: bool
    u_F_law: float
    d_x_hat_rate: float
    path_length: float


class VirtualTarget:
    """The adaptive virtual target (7) on a `auv_path.geometry.Path3D`.

    k1 (1/s^2) and k2 (1/s) > 0 (k1 = 0 is allowed: no adaptation). start 'path_start'
    puts the target at s0 (m); 'nearest' puts it, at the first step, at the point of the
    path nearest to the vehicle.
    """

    def __init__(self, path, k1, k2, s0=0.0, start='path_start', d_x_hat0=0.0,
                 loop_from=None):
        if start not in START_MODES:
            raise ValueError(f'target.start must be one of {START_MODES}, got {start!r}')
        self.retune(k1, k2)
        if not (math.isfinite(s0) and 0.0 <= s0 <= path.length):
            raise ValueError(f'target.s0 must be in [0, {path.length:.3f}] m (the path '
                             f'length), got {s0}')
        if loop_from is not None and not 0.0 <= loop_from < path.length:
            raise ValueError(f'loop_from must be in [0, {path.length:.3f}) m, got {loop_from}')
        self.path = path
        self.loop_from = loop_from
        self.start = start
        self.s = float(s0)
        self.d_x_hat = float(d_x_hat0)
        self.complete = False
        self._s_rate = 0.0
        self._d_rate = 0.0
        self._started = False

    def retune(self, k1, k2):
        """The gains of (7) (k1 >= 0, 1/s^2; k2 > 0, 1/s), from the next step on; s and
        d_x_hat are kept. ValueError for a bad gain."""
        for name, value in (('target.k1', k1), ('target.k2', k2)):
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f'{name} must be a finite number >= 0, got {value}')
        if not k2 > 0.0:
            raise ValueError(f'target.k2 must be > 0, got {k2}')
        self.k1 = float(k1)
        self.k2 = float(k2)

    def step(self, eta, nu_r, dt):
        """Advance by dt (s, >= 0; 0 on the first call) and evaluate at the new instant.

        eta = [x y z phi theta psi] (NED, rad), nu_r = [u_r v_r w_r p q r] relative to
        the water (only u_r enters (7)). Returns a TargetOutput.
        """
        if not (math.isfinite(dt) and dt >= 0.0):
            raise ValueError(f'time step must be finite and >= 0 s, got {dt}')
        if not self._started:
            self._started = True
            if self.start == 'nearest':
                self.s = self.path.nearest_arc_length(np.asarray(eta[:3], dtype=float))
        # 1. Advance the states with the previous derivatives (explicit Euler).
        self.s += dt * self._s_rate
        self.d_x_hat += dt * self._d_rate
        length = self.path.length
        if self.s >= length and self.loop_from is not None:
            self.s = self.loop_from + (self.s - length) % (length - self.loop_from)
        elif self.s >= length:
            self.s = length
            self.complete = True
        elif self.s < 0.0:
            self.s = 0.0
        # 2. This instant's frame, errors and law.
        point = self.path.evaluate(self.s)
        theta_F, psi_F = point.theta, point.psi
        errors = tracking_errors(eta, point.position, theta_F, psi_F)
        x_e, _, _, theta_e, psi_e = errors
        u_r = float(nu_r[0])
        u_law = target_speed(u_r, psi_e, theta_e, x_e, self.d_x_hat, self.k2)
        if self.complete or (self.s <= 0.0 and u_law < 0.0):
            u_F, d_rate = 0.0, 0.0
        else:
            u_F, d_rate = u_law, self.k1 * x_e
        self._s_rate, self._d_rate = u_F, d_rate
        return TargetOutput(
            position=point.position, theta_F=theta_F, psi_F=psi_F,
            q_F=u_F * point.dtheta_ds, r_F=u_F * point.cos_theta_dpsi_ds, u_F=u_F,
            s=self.s, d_x_hat=self.d_x_hat, errors=errors, segment=point.segment,
            complete=self.complete, u_F_law=u_law, d_x_hat_rate=d_rate, path_length=length)


def target_speed(u_r, psi_e, theta_e, x_e, d_x_hat, k2):
    """u_F of (7): u_r cos(psi_e^B) cos(theta_e^B) + k2 x_e + d_x_hat, m/s."""
    return u_r * math.cos(psi_e) * math.cos(theta_e) + k2 * x_e + d_x_hat


def output_error_rates(output, eta, nu):
    """Time derivatives of (x_e, y_e, z_e, theta_e, psi_e) for a TargetOutput and the
    vehicle's eta and absolute body velocity nu (see error_model.error_rates)."""
    return error_rates(eta, nu, output.position, output.theta_F, output.psi_F,
                       output.u_F, output.q_F, output.r_F)


def end_distance(errors):
    """The vehicle's distance from the path's end (m) for the errors (x_e, y_e, z_e, ...)
    of an instant the target is at the end: the target is then at the end point and
    R1 is a rotation, so it is |(x_e, y_e, z_e)|."""
    return math.sqrt(sum(float(e) ** 2 for e in errors[:3]))


def end_report(distance, band):
    """What completion means for the vehicle `distance` m from the path's end (the
    path/complete distance_to_end, `end_distance`): (distance, within `band` m, a
    sentence). The one wording of the path node's log and /diagnostics, the batch CLI
    and the runner: `the vehicle reached the end: 0.12 m from it, within the 3 m band
    (target.end_band)` or `end not reached: 8.4 m from the end, outside the 3 m band
    (target.end_band)`."""
    distance = float(distance)
    within = distance <= band
    if within:
        return distance, True, (f'the vehicle reached the end: {distance:.2f} m from it, '
                                f'within the {band:g} m band (target.end_band)')
    return distance, False, (f'end not reached: {distance:.1f} m from the end, outside '
                             f'the {band:g} m band (target.end_band)')
