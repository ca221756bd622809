"""Run a scenario in one process, without ROS: the nodes' own step objects (PathStep,
GuidanceStep, AutopilotStep: each node's whole per-instant work), called in the graph's
order with the same conversions at the message boundaries, so a batch trajectory is the
graph's trajectory (a test holds them to 1e-6 m). The runner keeps no node logic of its
own: the loiter retune, the STOP at the end and the navigation filters are the steps'.

    python -m auv_batch.batch [SCENARIO] [--fast]    # the run's end and its metrics table

Per control instant t_k (the lockstep protocol of the graph):
  plant output [-> sensor model, when plant sensors.enabled] -> odometry (Euler ->
  quaternion -> Euler) -> PathStep -> target message (quaternion of theta_F, psi_F)
  -> GuidanceStep -> reference (named vector) -> AutopilotStep -> actuator_cmd or
  wrench_cmd -> plant.step; path/complete -> the guidance's and the autopilot's
  complete_at.
"""

import argparse
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from auv_bag.bag_reader import RunData, Series
from auv_bringup.scenario import load_scenario
from auv_common import frames
from auv_common.cli import description
from auv_common.interfaces import REFERENCE_FIELDS
from auv_common.mission import MissionEnd
from auv_common.navigation import make_navigation
from auv_common.params import ConfigError, vehicle_from_parameters
from auv_common.reference import Reference
from auv_common.ros_io import seconds_to_ns
from auv_controller.autopilot import make_autopilot
from auv_controller.autopilot_step import AutopilotStep
from auv_dynamics.plant import ActuatorCommand, Plant, PlantConfig, WrenchCommand
from auv_dynamics.sensors import make_sensors
from auv_eval.compare import run_section
from auv_eval.compute import compute_metrics
from auv_eval.metrics import MetricSettings
from auv_eval.saturation import ActuatorRanges
from auv_guidance.guidance_step import GuidanceStep
from auv_guidance.laws import make_guidance
from auv_path.parameters import check_path_parameters, mission_target
from auv_path.path_step import PathStep


def odometry_round_trip(eta, nu):
    """(eta, nu) as a node reads them back from a nav_msgs/Odometry (ros_io.fill/read):
    the attitude goes through the quaternion."""
    q = frames.euler_to_quaternion(eta[3], eta[4], eta[5])
    phi, theta, psi = frames.quaternion_to_euler(*q)
    return ((float(eta[0]), float(eta[1]), float(eta[2]), phi, theta, psi),
            tuple(float(v) for v in nu))


def target_round_trip(out):
    """The guidance node's reading of the target message the path node makes of `out`."""
    q = frames.euler_to_quaternion(0.0, out.theta_F, out.psi_F)
    _, theta_F, psi_F = frames.quaternion_to_euler(*q)
    return (tuple(float(v) for v in out.position), theta_F, psi_F, float(out.u_F),
            float(out.q_F), float(out.r_F))


# BatchResult.extra: per-instant arrays beside the main ones (columns in this order)
METRIC_SERIES = {
    'nu': ('u', 'v', 'w', 'p', 'q', 'r'),                 # absolute body velocity
    'target': ('u_F', 'q_F', 'r_F', 'segment', 'path_length', 'd_x_hat'),
    'reference': None,                                    # REFERENCE_FIELDS
    'internals': None,                                    # the guidance law's INTERNAL_FIELDS
    'flow': ('alpha', 'beta'),                            # true, over ground
    'wrench': ('X_tau', 'M_tau', 'N_tau'),                # the autopilot's wrench_cmd
    'target_pose': ('x', 'y', 'z', 'theta_F', 'psi_F'),   # the target message's pose
}
# With the sensor model on, also (the odometry and water_velocity the nodes saw):
MEASURED_SERIES = {
    'measured_eta': ('x', 'y', 'z', 'phi', 'theta', 'psi'),
    'measured_nu': ('u', 'v', 'w', 'p', 'q', 'r'),
    'measured_nu_r': ('u_r', 'v_r', 'w_r', 'p', 'q', 'r'),
}


@dataclass
class BatchResult:
    """Arrays of one batch run, one row per control instant (from t_0)."""

    t: np.ndarray
    eta: np.ndarray             # the truth, as nu_r and the actuators (the sensor model's
    nu_r: np.ndarray            # measurements: extra MEASURED_SERIES)
    errors: np.ndarray          # x_e, y_e, z_e, theta_e, psi_e
    s: np.ndarray
    actuators: np.ndarray       # actual propeller rad/s, stern plane, rudder rad
    commands: np.ndarray        # commanded propeller rad/s, stern plane, rudder rad
    complete: bool
    status: str
    extra: dict = field(default_factory=dict)   # per-instant arrays for the metrics
    #   (see METRIC_SERIES), 'internal_fields': the guidance law's internals names and
    #   'actuator_ranges': the actuator limits (auv_eval.saturation.ActuatorRanges)
    error: str = ''                              # the exception that ended the run, if any
    end: str = ''       # how the path ended (auv_path.mission_target.EndState.text), once complete


class BatchRun:
    """One scenario's plant, target, guidance and autopilot in one process."""

    def __init__(self, scenario, plant_vehicle=None, fast=False):
        """`plant_vehicle`: the VehicleParams the PLANT simulates (e.g. with sampled
        coefficient factors, auv_batch.sweep); None = the scenario's. The autopilot
        always keeps the scenario's (nominal) coefficients. `fast`: the plant's RK4 runs
        compiled (auv_batch.fast_plant.FastPlant, the same arithmetic: tested equal)."""
        plant_params = scenario.node('plant')
        if plant_vehicle is None:
            plant_vehicle = vehicle_from_parameters(plant_params, 'plant')
        plant_class = Plant
        if fast:   # numba: its import and cache load cost a second; only for --fast
            from auv_batch.fast_plant import FastPlant as plant_class  # noqa: PLC0415
        self.plant = plant_class(plant_vehicle, PlantConfig.from_parameters(plant_params))
        # The plant node's sensor model (None: off, the nodes see the truth)
        self.sensors = make_sensors(plant_params, self.plant.config.control_period)
        # The nodes' step objects, each with its node's parameters (its own navigation
        # filter, navigation.*, and its mission end, mission.*, as the node has them);
        # the path node's target: the path's end (target.end_band, end_timeout) and the
        # longest step (control_period) as the node has them
        path_params = scenario.node('path')
        self.path, self.target = mission_target(path_params)
        self.path_step = PathStep(self.target, make_navigation(path_params, 'path'))
        guidance_params = scenario.node('guidance')
        self.guidance_step = GuidanceStep(
            make_guidance(guidance_params['law'], guidance_params),
            MissionEnd.from_parameters(guidance_params, 'guidance'),
            guidance_params['control_period'], make_navigation(guidance_params, 'guidance'))
        autopilot_params = scenario.node('autopilot')
        self.autopilot_step = AutopilotStep(
            make_autopilot(autopilot_params['law'], autopilot_params,
                           vehicle_from_parameters(autopilot_params, 'autopilot')),
            MissionEnd.from_parameters(autopilot_params, 'autopilot'),
            make_navigation(autopilot_params, 'autopilot'))
        self.command_input = plant_params['command_input']
        self.period_ns = seconds_to_ns(plant_params['control_period'])
        self.duration = float(scenario.runner['duration'])

    @property
    def guidance(self):
        """The guidance law the guidance step flies (replaceable before the run)."""
        return self.guidance_step.law

    @guidance.setter
    def guidance(self, law):
        self.guidance_step.law = law

    @property
    def autopilot(self):
        """The autopilot law the autopilot step flies (replaceable before the run)."""
        return self.autopilot_step.law

    @autopilot.setter
    def autopilot(self, law):
        self.autopilot_step.law = law

    def actuator_ranges(self):
        """The metrics' ActuatorRanges of this run: the plant's limits, the propeller's
        lower one 0 unless the autopilot reverses thrust."""
        return ActuatorRanges.of_vehicle(self.plant.vehicle, self.autopilot.mapping.reverse_thrust)

    def run(self, stop_on_complete=True, catch=()):
        """Run to the end of the path or of the scenario; returns a BatchResult.

        `catch`: exception types (e.g. AttitudeSingularityError, FloatingPointError)
        that end the run with status 'error' and the arrays up to the last instant
        instead of propagating (Monte Carlo keeps going)."""
        rows = {k: [] for k in ('t', 'eta', 'nu_r', 'errors', 's', 'actuators', 'commands')}
        extra = {k: [] for k in METRIC_SERIES}
        if self.sensors is not None:
            extra.update({k: [] for k in MEASURED_SERIES})
        complete, error = False, ''
        try:
            complete, status = self._loop(rows, extra, stop_on_complete)
        except catch as exc:  # an empty tuple catches nothing
            status, error = 'error', f'{type(exc).__name__}: {exc}'
        n = len(rows['commands'])
        arrays = {k: np.array(v[:n], dtype=float) for k, v in rows.items()}
        result_extra = {k: np.array(v[:n], dtype=float) for k, v in extra.items()}
        result_extra['internal_fields'] = tuple(self.guidance.INTERNAL_FIELDS)
        result_extra['actuator_ranges'] = self.actuator_ranges()
        end = '' if self.target.end is None else self.target.end.text
        return BatchResult(complete=complete, status=status, extra=result_extra, error=error,
                           end=end, **arrays)

    def _loop(self, rows, extra, stop_on_complete):
        """The lockstep loop; appends one row per instant; returns (complete, status)."""
        out = self.plant.output()
        last_ns = None
        while True:
            stamp_ns = out.k * self.period_ns
            dt = 0.0 if last_ns is None else (stamp_ns - last_ns) * 1e-9
            last_ns = stamp_ns
            measured = out if self.sensors is None else self.sensors.measure(out)
            eta, nu = odometry_round_trip(measured.eta, measured.nu)
            nu_r = tuple(float(v) for v in measured.nu_r)
            target = self.path_step.step(dt, eta, nu, nu_r).target
            target_msg = target_round_trip(target)
            guided = self.guidance_step.step(stamp_ns, dt, eta, nu, nu_r, target_msg).output
            reference = Reference.from_named(guided.reference.values(), guided.reference.rates())
            command = self.autopilot_step.step(stamp_ns, dt, reference, eta, nu, nu_r)
            if target.complete:   # path/complete, stamped t_c
                self.guidance_step.complete_at(stamp_ns)
                self.autopilot_step.complete_at(stamp_ns)
            rows['t'].append(stamp_ns * 1e-9)
            rows['eta'].append(out.eta)
            rows['nu_r'].append(out.nu_r)
            rows['errors'].append(target.errors)
            rows['s'].append(target.s)
            rows['actuators'].append(out.actuators)
            extra['nu'].append(out.nu)
            extra['target'].append((target.u_F, target.q_F, target.r_F, target.segment,
                                    target.path_length, target.d_x_hat))
            extra['reference'].append(guided.reference.values())
            extra['internals'].append(guided.internals)
            extra['flow'].append((out.alpha, out.beta))
            extra['wrench'].append((command.X_tau, command.M_tau, command.N_tau))
            extra['target_pose'].append(target_msg[0] + target_msg[1:3])
            if self.sensors is not None:
                extra['measured_eta'].append(measured.eta)
                extra['measured_nu'].append(measured.nu)
                extra['measured_nu_r'].append(measured.nu_r)
            rows['commands'].append((command.prop_speed, command.stern_plane, command.rudder))
            if target.complete and stop_on_complete:
                return True, 'complete'
            if out.t >= self.duration - 1e-9:
                return False, 'duration'
            if self.command_input == 'wrench':
                out = self.plant.step(WrenchCommand(command.X_tau, command.M_tau, command.N_tau))
            else:
                out = self.plant.step(ActuatorCommand(command.prop_speed, command.stern_plane,
                                                      command.rudder))


def run_data(result, name='batch'):
    """The batch run as an auv_bag.bag_reader.RunData (the topics and fields a bag of
    the graph has), so that auv_eval.compute.compute_metrics, the one definition of
    every metric, applies to it unchanged."""
    stamp_ns = np.round(result.t * 1e9).astype(np.int64)
    ex = result.extra

    def series(columns):
        return Series(stamp_ns, {k: np.asarray(v, dtype=float) for k, v in columns.items()})

    def cols(array, names):
        return {name: array[:, i] for i, name in enumerate(names)} if len(array) else \
            {name: np.zeros(0) for name in names}

    target = cols(ex['target'], METRIC_SERIES['target'])
    target.update(cols(ex['target_pose'], METRIC_SERIES['target_pose']))
    errors = cols(result.errors, ('x_e', 'y_e', 'z_e', 'theta_e', 'psi_e'))
    errors.update(s=result.s, u_F=target['u_F'], segment=target['segment'],
                  path_length=target['path_length'], d_x_hat=target['d_x_hat'])
    odom = cols(result.eta, ('x', 'y', 'z', 'phi', 'theta', 'psi'))
    odom.update(cols(ex['nu'], METRIC_SERIES['nu']))
    joints = ('propeller', 'stern_plane', 'rudder')
    topics = {
        'path/errors': errors,
        'target': {k: target[k] for k in ('x', 'y', 'z', 'theta_F', 'psi_F', 'u_F', 'q_F',
                                          'r_F')},
        'odometry': odom,
        'water_velocity': cols(result.nu_r, MEASURED_SERIES['measured_nu_r']),
        'guidance/reference': cols(ex['reference'], REFERENCE_FIELDS),
        'guidance/internals': cols(ex['internals'], ex['internal_fields']),
        'truth/state': cols(ex['flow'], METRIC_SERIES['flow']),
        'actuator_state': cols(result.actuators, joints),
        'actuator_cmd': cols(result.commands, joints),
        'wrench_cmd': cols(ex['wrench'], METRIC_SERIES['wrench']),
    }
    if 'measured_eta' in ex:  # the sensor model was on: the graph's topics of the truth
        topics['truth/odometry'] = topics['odometry']
        topics['truth/water_velocity'] = topics['water_velocity']
        measured = cols(ex['measured_eta'], MEASURED_SERIES['measured_eta'])
        measured.update(cols(ex['measured_nu'], MEASURED_SERIES['measured_nu']))
        topics['odometry'] = measured
        topics['water_velocity'] = cols(ex['measured_nu_r'], MEASURED_SERIES['measured_nu_r'])
    return RunData(name=name, bag_dir='', series={k: series(v) for k, v in topics.items()})


def batch_metrics(result, name='batch', settings=None):
    """auv_eval.compute.compute_metrics of a BatchResult (via run_data; the actuator
    limits from the result, as a bag has them in its scenario)."""
    return compute_metrics(run_data(result, name), settings or MetricSettings(),
                           ranges=result.extra.get('actuator_ranges'))


def run_batch(scenario, fast=False):
    """BatchRun(scenario).run(): the whole scenario in this process, ending as the graph
    run does (at the path's end if runner.stop_at_path_end, else at runner.duration).
    `fast`: compiled plant RK4 (same results, see BatchRun)."""
    return BatchRun(scenario, fast=fast).run(bool(scenario.runner['stop_at_path_end']))


def main(argv=None):
    parser = argparse.ArgumentParser(prog='python -m auv_batch.batch',
                                     description=description(__doc__))
    parser.add_argument('scenario', nargs='*', help='scenario parameter file(s), applied in '
                        'order (default: the paper, method 1)')
    parser.add_argument('--fast', action='store_true', help='compiled plant RK4 (numba)')
    args = parser.parse_args(argv)
    try:
        scenario = load_scenario(args.scenario or None)
    except ConfigError as error:
        print(f'error: {error}', file=sys.stderr)
        return 2
    changes, warnings = check_path_parameters(scenario.node('path'))
    for change in changes:
        print(f'note: path.fit_to_vehicle: {change}', file=sys.stderr)
    for warning in warnings:
        print(f'warning: path.feasibility: {warning}', file=sys.stderr)
    start = time.perf_counter()
    result = run_batch(scenario, fast=args.fast)
    wall = time.perf_counter() - start
    print(f'{scenario.name}: {result.status} at t = {result.t[-1]:.1f} s, {wall:.2f} s wall '
          f'(x{result.t[-1] / wall:.0f} real time)')
    if result.end:
        print(f'  {result.end}')
    for line in run_section(batch_metrics(result, scenario.name)):
        print(line)
    return 0


if __name__ == '__main__':
    sys.exit(main())
