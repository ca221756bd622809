"""Validation figures of the coupled plant against Prestero's thesis (docs/vehicle.md).

    python -m auv_dynamics.validation [--step SECONDS]

prints the steady speed at 1500 rpm, the turn with 4 deg rudder (yaw rate, surge, sway),
the pitch at 1, 2, 3, 3.8 s after a -4 deg and a +8 deg stern-plane step, the steady
roll from the propeller torque, the same figures with the integration step halved, and
beside them the thesis's figure (`PRESTERO`, the table "Values to check against" of
docs/vehicle.md) and how far the plant is from it.

With these coefficients the straight run is OPEN-LOOP UNSTABLE (the Munk moments
N_uv = -24, M_uw = +24 outweigh the fin and damping terms N_ur, M_uq: the linearisation at
1.54 m/s has a real yaw eigenvalue of about +1.0 /s and a pitch pair of about
+0.44 +- 0.16j /s). The propeller torque's roll transient excites them, and with the
fins locked at zero the vehicle settles into a turn with diving oscillations. So the
steady-state runs hold the unstable modes with a weak feedback that vanishes at the
equilibrium (`hold_fins`): in the straight run the fins end at 0 (checked), in the turn
the rudder is 4 deg and the stern planes only hold the pitch. The pitch-step runs (3.8 s)
are open loop. The vehicle starts at the steady speed, fins at 0, in still water, with
the multiplier 1 and B = W.
"""

import argparse
import math

from auv_common.cli import description
from auv_common.params import (default_files, merge_parameter_files, node_defaults,
                               parameters_for, vehicle_from_parameters)
from auv_common.propeller import rpm_to_rad_s
from auv_dynamics.plant import ActuatorCommand, Plant, PlantConfig

NOMINAL_RPM = 1500.0
START_SPEED = 1.54  # m/s, initial surge for every run
HOLD_GAIN_RATE = 2.0   # s, fin angle per pitch/yaw rate
HOLD_GAIN_ANGLE = 1.0  # fin angle per pitch/yaw angle
PITCH_TIMES = (1.0, 2.0, 3.0, 3.8)

# The thesis's figures as public REMUS codes read them (docs/vehicle.md, "Values to check
# against"; a test checks that table against this one): name -> (low, high, tight).
# A single value has low == high. Tight figures must be within TIGHT_TOLERANCE of the
# range or value (the thesis's rounding); loose ones are sign and order of magnitude
# only (the pitch steps come out 20-25 % weaker in every public re-implementation).
PRESTERO = {
    'steady_speed_m_s': (1.544, 1.544, True),
    'steady_roll_deg': (-5.0, -5.0, False),
    'turn_yaw_rate_deg_s': (-9.5, -9.0, True),
    'turn_surge_m_s': (1.38, 1.40, True),
    'turn_sway_m_s': (0.04, 0.07, True),
    'pitch_-4deg_at_1s_deg': (1.0, 1.0, False),
    'pitch_-4deg_at_2s_deg': (6.0, 6.0, False),
    'pitch_-4deg_at_3s_deg': (15.5, 15.5, False),
    'pitch_-4deg_at_3.8s_deg': (24.5, 24.5, False),
    'depth_-4deg_at_3.8s_m': (-0.47, -0.47, False),
    'pitch_+8deg_at_1s_deg': (-2.3, -2.3, False),
    'pitch_+8deg_at_2s_deg': (-12.0, -12.0, False),
    'pitch_+8deg_at_3s_deg': (-26.0, -26.0, False),
    'pitch_+8deg_at_3.8s_deg': (-36.5, -36.5, False),
}
TIGHT_TOLERANCE = 0.01  # relative to the middle of the range


def against_prestero(name, value):
    """(thesis text, verdict text) of one figure: '' for figures the thesis lacks.

    The verdict is 'ok' for a tight figure within 1 % of its range or value, 'OFF' for
    one outside, and for a loose figure the ratio plant / thesis ('x0.83'), or 'SIGN'
    when the signs differ."""
    if name not in PRESTERO:
        return '', ''
    low, high, tight = PRESTERO[name]
    thesis = f'{low:g}' if low == high else f'{low:g}..{high:g}'
    middle = 0.5 * (low + high)
    if tight:
        slack = TIGHT_TOLERANCE * abs(middle)
        inside = low - slack <= value <= high + slack
        return thesis, 'ok' if inside else 'OFF'
    if value * middle <= 0.0:
        return thesis, 'SIGN'
    return thesis, f'x{value / middle:.2f}'


def load_vehicle():
    """The nominal VehicleParams of the installed config/remus100.yaml."""
    values = parameters_for('plant', merge_parameter_files(default_files()))
    return vehicle_from_parameters(values, 'config/remus100.yaml')


def hold_fins(out, hold_pitch=True, hold_yaw=True):
    """(stern plane, rudder) in rad of the weak stabilising feedback: zero at a straight
    level run; positive fin angles pitch down / yaw to port (signs of M_uuds, N_uudr)."""
    theta, psi = out.eta[4], out.eta[5]
    q, r = out.nu[4], out.nu[5]
    ds = HOLD_GAIN_RATE * q + HOLD_GAIN_ANGLE * theta if hold_pitch else 0.0
    dr = HOLD_GAIN_RATE * r + HOLD_GAIN_ANGLE * psi if hold_yaw else 0.0
    return ds, dr


def make_plant(vehicle, step, rpm=NOMINAL_RPM):
    """A coupled plant at `START_SPEED`, still water, nominal coefficients."""
    config = PlantConfig.still_water(integration_step=step,
                                     initial_nu=(START_SPEED, 0, 0, 0, 0, 0), initial_rpm=rpm)
    return Plant(vehicle, config)


def straight_run(vehicle, step, duration=60.0, roll_window=10.0):
    """Steady straight run at 1500 rpm: (u m/s, roll deg, |fins| max deg at the end).

    The roll rings at about 0.8 Hz with only the quadratic K_p|p| damping, so the steady
    roll is the mean over the last `roll_window` s."""
    plant = make_plant(vehicle, step)
    out = plant.output()
    n = rpm_to_rad_s(NOMINAL_RPM)
    steps = int(round(duration / plant.config.control_period))
    window = int(round(roll_window / plant.config.control_period))
    rolls = []
    for i in range(steps):
        ds, dr = hold_fins(out)
        out = plant.step(ActuatorCommand(n, ds, dr))
        if i >= steps - window:
            rolls.append(out.eta[3])
    return (out.nu_r[0], math.degrees(sum(rolls) / len(rolls)),
            math.degrees(max(abs(out.actuators[1]), abs(out.actuators[2]))))


def turn_run(vehicle, step, rudder_deg=4.0, duration=60.0):
    """Steady turn at 1500 rpm with `rudder_deg`: (yaw rate deg/s, u m/s, v m/s)."""
    plant = make_plant(vehicle, step)
    out = plant.output()
    n, dr = rpm_to_rad_s(NOMINAL_RPM), math.radians(rudder_deg)
    for _ in range(int(round(duration / plant.config.control_period))):
        ds, _ = hold_fins(out, hold_yaw=False)
        out = plant.step(ActuatorCommand(n, ds, dr))
    return math.degrees(out.nu[5]), out.nu[0], out.nu[1]


def pitch_step(vehicle, step, stern_deg):
    """Open-loop stern-plane step from a straight run: (pitch deg at PITCH_TIMES, depth m
    at the last)."""
    plant = make_plant(vehicle, step)
    cmd = ActuatorCommand(rpm_to_rad_s(NOMINAL_RPM), math.radians(stern_deg), 0.0)
    period = plant.config.control_period
    pitch, depth = [], 0.0
    out = plant.output()
    for t in PITCH_TIMES:
        while out.t < t - 1e-9:
            out = plant.step(cmd)
        if abs(out.t - t) > 1e-9:
            raise ValueError(f'pitch time {t} s is not a multiple of the control period {period} s')
        pitch.append(math.degrees(out.eta[4]))
        depth = out.eta[2]
    return pitch, depth


def figures(vehicle, step):
    """Every validation figure at integration step `step`, as a flat {name: value}."""
    u, roll, fins = straight_run(vehicle, step)
    yaw_rate, u_turn, v_turn = turn_run(vehicle, step)
    result = {'steady_speed_m_s': u, 'steady_roll_deg': roll, 'straight_fins_deg': fins,
              'turn_yaw_rate_deg_s': yaw_rate, 'turn_surge_m_s': u_turn, 'turn_sway_m_s': v_turn}
    for stern in (-4.0, 8.0):
        pitch, depth = pitch_step(vehicle, step, stern)
        for t, value in zip(PITCH_TIMES, pitch):
            result[f'pitch_{stern:+.0f}deg_at_{t:g}s_deg'] = value
        result[f'depth_{stern:+.0f}deg_at_{PITCH_TIMES[-1]:g}s_m'] = depth
    return result


def default_step():
    """The plant's integration step from its defaults (config/plant.yaml)."""
    return float(node_defaults('plant')['integration_step'])


def main(argv=None):
    parser = argparse.ArgumentParser(prog='python -m auv_dynamics.validation',
                                     description=description(__doc__))
    parser.add_argument('--step', type=float, default=None,
                        help='integration step, s (default: the plant\'s, config/plant.yaml)')
    args = parser.parse_args(argv)
    if args.step is None:
        args.step = default_step()
    vehicle = load_vehicle()
    full = figures(vehicle, args.step)
    half = figures(vehicle, args.step / 2.0)
    print(f'REMUS-100 coupled plant, RK4, integration step {args.step} s '
          f'(and {args.step / 2} s), 1500 rpm, B = W = {vehicle.weight} N')
    print(f'{"figure":30s} {"step":>10s} {"step/2":>10s} {"change %":>9s} '
          f'{"Prestero":>11s}  plant vs Prestero')
    for name, value in full.items():
        other = half[name]
        change = 100.0 * (other - value) / abs(value) if value != 0.0 else 0.0
        thesis, verdict = against_prestero(name, value)
        print(f'{name:30s} {value:10.5f} {other:10.5f} {change:9.4f} {thesis:>11s}  {verdict}')
    print('Prestero: the thesis (docs/vehicle.md). ok / OFF: a tight figure within 1 % of it or '
          'not; xN: a loose figure, plant / thesis (public models are 20-25 % weaker in pitch)')
    return full, half


if __name__ == '__main__':
    main()
