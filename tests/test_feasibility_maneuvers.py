"""The feasibility limits (auv_path.feasibility.maneuver_limits) against the manoeuvres of
the coupled plant, for the nominal REMUS-100 and for plants whose thrust, fin lift, yaw
damping or drag differ, each described by its own vehicle.*: the turn
radius at full rudder (a turning circle at the rpm of 1 m/s straight, the speed falling
in the turn) and the steepest climb with the stern plane at its limit (speed held at
u_rd by the propeller, heading held by the rudder: Prestero's straight run is unstable
in yaw, and the propeller's torque heels the vehicle 2-3 deg; at 0.3x and 0.4x thrust
the propeller at full rpm holds less than u_rd there, and the limit is the one at that
speed)."""

import math

import numpy as np
import pytest

from auv_common.params import node_defaults, vehicle_from_parameters
from auv_common.vehicle_model import AttitudeSingularityError
from auv_dynamics.plant import ActuatorCommand, Plant, PlantConfig
from auv_path.feasibility import maneuver_limits

DEFAULTS = node_defaults('path')
PLANTS = {
    'nominal': {},
    'thrust 0.5x': {'prop_thrust_nominal': 0.5}, 'thrust 2x': {'prop_thrust_nominal': 2.0},
    'fin lift 0.5x': dict.fromkeys(('Y_uudr', 'Z_uuds', 'M_uuds', 'N_uudr'), 0.5),
    'fin lift 2x': dict.fromkeys(('Y_uudr', 'Z_uuds', 'M_uuds', 'N_uudr'), 2.0),
    'yaw damping 0.5x': {'N_ur': 0.5, 'N_rr': 0.5}, 'yaw damping 2x': {'N_ur': 2.0, 'N_rr': 2.0},
    'drag 0.7x': {'X_uu': 0.7}, 'drag 1.5x': {'X_uu': 1.5},
    # the propeller cannot hold 1 m/s in the climb at full rpm: the limit at its speed
    'thrust 0.4x': {'prop_thrust_nominal': 0.4}, 'thrust 0.3x': {'prop_thrust_nominal': 0.3},
}


def described(factors):
    return vehicle_from_parameters({**DEFAULTS, **{f'vehicle.{k}': DEFAULTS[f'vehicle.{k}'] * f
                                                   for k, f in factors.items()}}, 'path')


def fly(vehicle, stern, rudder, hold, u_rd=1.0, t_end=160.0):
    """The plant from 1 m/s with the fins as given (rudder None: heading held at 0);
    hold: rpm by a PI holding u_r = u_rd (up to prop_rpm_max), else fixed at the rpm of
    u_rd straight. The mean nu_r and eta over the last 30 s; None if the vehicle pitches
    beyond the model's 85 deg."""
    n0 = math.sqrt(-vehicle.X_uu * u_rd ** 2
                   / (vehicle.K_T * vehicle.rho * vehicle.prop_diameter ** 4))   # rev/s
    plant = Plant(vehicle, PlantConfig.still_water(initial_nu=(u_rd, 0, 0, 0, 0, 0),
                                                   initial_rpm=60.0 * n0))
    n, integral, rows, out = n0, 0.0, [], None
    n_max = vehicle.prop_speed_max / (2.0 * math.pi)
    while plant.t < t_end:
        if hold and out is not None:
            error = u_rd - out.nu_r[0]
            integral += 0.1 * error
            n = min(max(n0 * (1.0 + 2.0 * error + 0.5 * integral), 0.0), n_max)
        fin = rudder
        if rudder is None:
            fin = 0.0 if out is None else float(np.clip(2.0 * out.eta[5] + 3.0 * out.nu_r[5],
                                                        -vehicle.fin_angle_max,
                                                        vehicle.fin_angle_max))
        try:
            out = plant.step(ActuatorCommand(2.0 * math.pi * n, stern, fin))
        except AttitudeSingularityError:
            return None
        if out.t > t_end - 30.0:
            rows.append((out.nu_r, out.eta))
    return np.mean([r[0] for r in rows], axis=0), np.mean([r[1] for r in rows], axis=0)


@pytest.mark.parametrize('name', list(PLANTS))
def test_predicted_turn_and_climb_are_what_the_plant_flies(name):
    vehicle = described(PLANTS[name])
    limits = maneuver_limits(vehicle, 1.0)
    nu, _ = fly(vehicle, 0.0, vehicle.fin_angle_max, hold=False)
    assert nu[0] < 0.95                 # the turn slows the vehicle at a fixed rpm ...
    radius = math.hypot(nu[0], nu[1]) / abs(nu[5])
    assert radius == pytest.approx(limits.turn_radius, rel=0.01)   # ... not its radius
    climbed = fly(vehicle, -vehicle.fin_angle_max, None, hold=True)
    if climbed is None:
        # Fins twice as strong overpower the restoring moment beyond the steady state
        # the trim finds (64.6 deg): the vehicle pitches on, over the 85 deg of the model.
        assert name == 'fin lift 2x' and limits.climb > math.radians(60.0)
        return
    nu, eta = climbed
    assert abs(nu[0] - limits.speed) < 0.01 and abs(eta[5]) < 0.01
    assert eta[4] - math.atan2(nu[2], nu[0]) == pytest.approx(limits.climb, rel=0.05)
    assert (limits.speed < 0.9) == (name == 'thrust 0.3x')    # 0.86 m/s: 18.4 deg, not 26.8
