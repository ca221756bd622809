"""What the autopilot laws whose per-instant maths is a pure kernel function share (no
ROS): the class that holds the kernel's state and calls it, the check of the inputs, and
the Command of a kernel's result.

A kernel is `kernel(state, ref, eta, nu_r, dt, gains, model, mapping) -> (state,
(X_tau, M_tau, N_tau, prop_speed, stern_plane, rudder), internals)`: floats and plain
tuples in and out (ref: the 16 values of an auv_common.reference.Reference; gains: the
law's kernel_gains(gains); model: auv_common.decoupled_model.model_coefficients;
mapping: ActuatorMapping.constants(); internals in the law's INTERNAL_FIELDS order), no
objects with methods, no dicts, scalar maths by math.*: a compiled loop can run the same
source (auv_controller.basmc.basmc_step, basmc_aware.aware_step, pid.pid_step).
"""

import math

from auv_common.decoupled_model import model_coefficients
from auv_controller.actuators import check_demands
from auv_controller.command import Command


def check_inputs(eta, nu_r, dt):
    """(eta, nu_r) as tuples of 6 floats; ValueError naming what is not usable."""
    eta = tuple(float(v) for v in eta)
    nu_r = tuple(float(v) for v in nu_r)
    if len(eta) != 6 or len(nu_r) != 6:
        raise ValueError(f'eta and nu_r must have 6 elements, got {len(eta)}, {len(nu_r)}')
    if not all(map(math.isfinite, eta + nu_r)):
        raise ValueError('eta or nu_r has non-finite values')
    if not (math.isfinite(dt) and dt >= 0.0):
        raise ValueError(f'time step must be finite and >= 0, got {dt}')
    if abs(math.cos(eta[4])) < 1e-3:
        raise ValueError(f'pitch angle {eta[4]} rad is at +-90 deg: the yaw law (11) is singular')
    return eta, nu_r


def law_command(internal_fields, command, internals, u_r):
    """The Command of a kernel's (X_tau, M_tau, N_tau, prop_speed, stern_plane, rudder)
    and internals; ValueError (the actuator mapping's) if a demand X_tau_demand,
    M_tau_demand, N_tau_demand or u_r is not finite."""
    named = dict(zip(internal_fields, map(float, internals)))
    check_demands(named['X_tau_demand'], named['M_tau_demand'], named['N_tau_demand'], u_r)
    return Command(*command, internals=named)


class KernelLaw:
    """An AutopilotLaw (auv_controller.law_protocol) whose maths is the pure function
    KERNEL: `state` is what KERNEL takes and returns (INITIAL_STATE() before the first
    instant), `kernel_gains` the plain tuple KERNEL_GAINS(gains), `model` the nominal
    vehicle's model_coefficients. A subclass sets LAW, INTERNAL_FIELDS, KERNEL,
    KERNEL_GAINS and INITIAL_STATE (as staticmethods), and `check(dt)` if the kernel
    needs more of dt than check_inputs asks."""

    LAW = None
    INTERNAL_FIELDS = ()

    def __init__(self, gains, vehicle, mapping):
        self.vehicle = vehicle
        self.model = model_coefficients(vehicle)
        self.state = self.INITIAL_STATE()
        self.retune(gains, mapping)

    def retune(self, gains, mapping):
        """New gains and actuator mapping from the next step on; the state is kept (a
        parameter change at run time)."""
        self.gains = gains
        self.mapping = mapping
        self.kernel_gains = self.KERNEL_GAINS(gains)

    def check(self, dt):
        """ValueError if the kernel cannot take the time step dt (check_inputs passed)."""

    def step(self, reference, eta, nu_r, dt):
        """The command of this instant, dt seconds after the previous one (0 on the first).

        reference: auv_common.reference.Reference; eta = [x y z phi theta psi] (NED,
        rad); nu_r = [u_r v_r w_r p q r] relative to the water (m/s, rad/s). The state
        changes only if the step succeeds.
        """
        eta, nu_r = check_inputs(eta, nu_r, dt)
        self.check(dt)
        state, command, internals = self.KERNEL(self.state, reference, eta, nu_r, dt,
                                                self.kernel_gains, self.model,
                                                self.mapping.constants())
        result = law_command(self.INTERNAL_FIELDS, command, internals, nu_r[0])
        self.state = state
        return result
