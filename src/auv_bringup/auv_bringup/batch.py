"""Run a scenario in one process, without ROS: the same core objects as the four nodes,
called in the same order with the same conversions at the message boundaries, so a
batch trajectory is the graph's trajectory (a test holds them to 1e-6 m).

    python -m auv_bringup.batch [SCENARIO]     # prints the run's summary

Per control instant t_k (the lockstep protocol of the graph):
  plant output -> odometry (Euler -> quaternion -> Euler) -> path node (VirtualTarget)
  -> target message (quaternion of theta_F, psi_F) -> guidance node (guidance_inputs,
  law.step) -> reference (named vector) -> autopilot (law.step) -> actuator_cmd or
  wrench_cmd -> plant.step.
"""

import argparse
import sys
from dataclasses import dataclass, field

import numpy as np

from auv_common import frames
from auv_common.params import ConfigError, vehicle_from_parameters
from auv_common.ros_io import seconds_to_ns


def odometry_round_trip(eta, nu):
    """(eta, nu) as a node reads them back from a nav_msgs/Odometry (ros_io.fill/read):
    the attitude goes through the quaternion."""
    q = frames.euler_to_quaternion(eta[3], eta[4], eta[5])
    phi, theta, psi = frames.quaternion_to_euler(*q)
    return (np.array([float(eta[0]), float(eta[1]), float(eta[2]), phi, theta, psi]),
            np.array([float(v) for v in nu]))


def target_round_trip(out):
    """The guidance node's reading of the target message the path node makes of `out`."""
    q = frames.euler_to_quaternion(0.0, out.theta_F, out.psi_F)
    _, theta_F, psi_F = frames.quaternion_to_euler(*q)
    return (np.array([float(v) for v in out.position]), theta_F, psi_F, float(out.u_F),
            float(out.q_F), float(out.r_F))


@dataclass
class BatchResult:
    """Arrays of one batch run, one row per control instant (from t_0)."""

    t: np.ndarray
    eta: np.ndarray
    nu_r: np.ndarray
    errors: np.ndarray          # x_e, y_e, z_e, theta_e, psi_e
    s: np.ndarray
    actuators: np.ndarray       # actual propeller rad/s, stern plane, rudder rad
    commands: np.ndarray        # commanded propeller rad/s, stern plane, rudder rad
    complete: bool
    status: str
    extra: dict = field(default_factory=dict)


class BatchRun:
    """One scenario's plant, target, guidance and autopilot in one process."""

    def __init__(self, scenario):
        from auv_controller.autopilot import make_autopilot
        from auv_dynamics.plant import Plant, PlantConfig
        from auv_guidance.ilos import make_guidance
        from auv_path.parameters import path_and_target
        plant_params = scenario.node('plant')
        self.plant = Plant(vehicle_from_parameters(plant_params, 'plant'),
                           PlantConfig.from_parameters(plant_params))
        self.path, self.target = path_and_target(scenario.node('path'))
        guidance_params = scenario.node('guidance')
        self.guidance = make_guidance(guidance_params['law'], guidance_params)
        autopilot_params = scenario.node('autopilot')
        self.autopilot = make_autopilot(autopilot_params['law'], autopilot_params,
                                        vehicle_from_parameters(autopilot_params, 'autopilot'))
        self.command_input = plant_params['command_input']
        self.period_ns = seconds_to_ns(plant_params['control_period'])
        self.duration = float(scenario.runner['duration'])

    def run(self, stop_on_complete=True):
        """Run to the end of the path or of the scenario; returns a BatchResult."""
        from auv_controller.reference import Reference
        from auv_dynamics.plant import ActuatorCommand, WrenchCommand
        from auv_guidance.error_rates import guidance_inputs
        rows = {k: [] for k in ('t', 'eta', 'nu_r', 'errors', 's', 'actuators', 'commands')}
        out = self.plant.output()
        last_ns = None
        complete = False
        status = 'duration'
        while True:
            stamp_ns = out.k * self.period_ns
            dt = 0.0 if last_ns is None else (stamp_ns - last_ns) * 1e-9
            last_ns = stamp_ns
            eta, nu = odometry_round_trip(out.eta, out.nu)
            nu_r = np.array([float(v) for v in out.nu_r])
            target = self.target.step(eta, nu_r, dt)
            errors, frame = guidance_inputs(eta, nu, *target_round_trip(target))
            guided = self.guidance.step(errors, frame, dt)
            reference = Reference.from_named(guided.reference.values(), guided.reference.rates())
            command = self.autopilot.step(reference, eta, nu_r, dt)
            rows['t'].append(stamp_ns * 1e-9)
            rows['eta'].append(out.eta)
            rows['nu_r'].append(out.nu_r)
            rows['errors'].append(target.errors)
            rows['s'].append(target.s)
            rows['actuators'].append(out.actuators)
            rows['commands'].append((command.prop_speed, command.stern_plane, command.rudder))
            if target.complete and stop_on_complete:
                complete, status = True, 'complete'
                break
            if out.t >= self.duration - 1e-9:
                break
            if self.command_input == 'wrench':
                out = self.plant.step(WrenchCommand(command.X_tau, command.M_tau, command.N_tau))
            else:
                out = self.plant.step(ActuatorCommand(command.prop_speed, command.stern_plane,
                                                      command.rudder))
        arrays = {k: np.array(v, dtype=float) for k, v in rows.items()}
        return BatchResult(complete=complete, status=status, **arrays)


def run_batch(scenario):
    """BatchRun(scenario).run(): the whole scenario in this process, ending as the graph
    run does (at the path's end if runner.stop_at_path_end, else at runner.duration)."""
    return BatchRun(scenario).run(bool(scenario.runner['stop_at_path_end']))


def main(argv=None):
    import time
    from auv_bringup.scenario import load_scenario
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('scenario', nargs='?')
    args = parser.parse_args(argv)
    try:
        scenario = load_scenario(args.scenario)
    except ConfigError as error:
        print(f'error: {error}', file=sys.stderr)
        return 2
    start = time.perf_counter()
    result = run_batch(scenario)
    wall = time.perf_counter() - start
    e = result.errors
    after = result.t > 100.0
    print(f'{scenario.name}: {result.status} at t = {result.t[-1]:.1f} s, {wall:.2f} s wall '
          f'(x{result.t[-1] / wall:.0f} real time)')
    print(f'  RMS y_e, z_e after 100 s: {np.sqrt(np.mean(e[after, 1] ** 2)):.3f} m, '
          f'{np.sqrt(np.mean(e[after, 2] ** 2)):.3f} m; stern plane TV/s '
          f'{np.degrees(np.abs(np.diff(result.actuators[:, 1])).sum()) / result.t[-1]:.2f} deg/s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
