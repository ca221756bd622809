"""The closed loop of one batch run compiled as a whole with numba (a first cut).

    python -m auv_batch.compiled_loop [SCENARIO ...]    # the run, compiled, against BatchRun

auv_batch.batch.BatchRun steps the nodes' step objects in Python, one control instant at
a time; here every instant of the run is one compiled loop: the plant's RK4 (the kernels
of auv_batch.fast_plant), the virtual target (7) on the path's segments, the guidance
law and the autopilot law, with the message round trips (Euler -> quaternion -> Euler)
and the rows BatchResult holds. The maths is the project's own source compiled as it is
(auv_batch.compile_source.compiled: numba.njit of a function and of all it calls):

- the laws' kernels: auv_guidance.ilos.improved_ilos_step with adaptive_los_output,
  classic_ilos_step with reference_from, projected_ilos.projected_ilos_step, and the
  KERNEL of an autopilot KernelLaw (auv_controller.basmc.basmc_step, pid.pid_step,
  basmc_aware.aware_step) and the adaptive thrust map's estimator, with their gains as
  the classes hold them;
- the errors and their rates (auv_guidance.error_rates.guidance_inputs), the target's
  speed (auv_path.virtual_target.target_speed), the path segments' `frame` methods
  (auv_path.geometry.Line, Arc, Helix: the method's code run on a named tuple of the
  segment's attributes), the actuators' `clip_command` and `at`, the plant's
  body_current and flow_angles, the quaternion conversions of auv_common.frames.

What this module writes itself is the bookkeeping of the step objects (which state goes
where, Path3D.locate's search, VirtualTarget.step's clamping at the ends, the end band
and wait of auv_path.mission_target, the StepLimit of a step, ActuatorLimits.clip_command
without its check), held to BatchRun by tests/test_compiled_loop.py (1e-9 m).

What it covers: the coupled plant with actuator input (a constant or Gauss-Markov
current, the uncertainty schedule), no sensor model, no navigation filters, a path of
lines, arcs and helices with the target started at s0, the improved, classic or
projected ILOS, an autopilot whose law is a KernelLaw (its kernel compiled), a run that
ends at the path's end or at the duration, with or without the adaptive thrust map
(auv_controller.thrust_map.thrust_gain_step). Anything else (another law, a sensor
model, a navigation filter, a clothoid, a run that goes on after the path's end) runs
BatchRun's Python steps, and the run says so (`run_compiled` returns the reason).

Compiled with cache=True: the first process compiles (tens of seconds), later ones load
the cache from __pycache__ (once per process, at the first run).
"""

import argparse
import collections
import dataclasses
import math
import sys
import time

import numpy as np
from numba.core.errors import NumbaError, UnsupportedBytecodeError

from auv_batch import fast_plant
from auv_batch.compile_source import compiled, method_function, with_globals
from auv_batch.batch import BatchResult, BatchRun
from auv_bringup.scenario import load_scenario
from auv_common import frames, propeller
from auv_common.cli import description
from auv_common.params import ConfigError
from auv_common.vehicle_model import check_pitch
from auv_controller import thrust_map
from auv_controller.kernel_law import KernelLaw
from auv_controller.thrust_map import AdaptiveThrustLaw
from auv_dynamics import actuators
from auv_dynamics import plant as plant_module
from auv_dynamics.actuators import ActuatorLimits
from auv_dynamics.current import ConstantCurrent, GaussMarkovCurrent
from auv_guidance import error_rates, ilos, projected_ilos
from auv_path import geometry, virtual_target
from auv_path.mission_target import TIME_SLACK
from auv_path.time_step import SLACK
from auv_path.virtual_target import end_report

# --- The path's segments: their `frame` methods on named tuples ------------------------
LineFrame = collections.namedtuple('LineFrame', 'start direction theta psi psi_offset')
ArcFrame = collections.namedtuple('ArcFrame', 'radius t0 n0 centre psi_refs length '
                                  'psi_offset')
HelixFrame = collections.namedtuple('HelixFrame', 'c a0 sense axis radius start rise theta '
                                    'heading psi_offset cos_dpsi')
SEGMENTS = {   # kind: (index, named tuple, private attributes its frame reads)
    'line': (0, LineFrame, ()),
    'arc': (1, ArcFrame, ('_psi_refs',)),
    'helix': (2, HelixFrame, ('_cos_dpsi',)),
}
line_frame = method_function(geometry.Line.frame, 'line_frame')
arc_frame = method_function(geometry.Arc.frame, 'arc_frame', SEGMENTS['arc'][2])
helix_frame = method_function(geometry.Helix.frame, 'helix_frame', SEGMENTS['helix'][2])


def segment_tuple(segment):
    """The named tuple of a Line, Arc or Helix that its compiled `frame` reads."""
    _, kind, private = SEGMENTS[segment.kind]
    values = []
    for field in kind._fields:
        value = getattr(segment, '_' + field if '_' + field in private else field)
        values.append(np.array(value, dtype=float) if isinstance(value, (list, np.ndarray))
                      else float(value))
    return kind(*values)


_PLACEHOLDERS = {   # a segment of each kind, for a path that has none of it
    'line': lambda: geometry.Line((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), 1.0),
    'arc': lambda: geometry.Arc((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), 1.0, 1.0),
    'helix': lambda: geometry.Helix((0.0, 0.0, 0.0), 0.0, 1.0, 1.0, 1.0, 1),
}


def path_tuple(path):
    """(a Path3D as `evaluate` takes it: kinds, index within the kind, starts, lengths,
    L, lines, arcs, helices; ''), or (None, the reason) for a path with a segment of a
    kind that has no compiled frame."""
    kinds, local, groups = [], [], {kind: [] for kind in SEGMENTS}
    for segment in path.segments:
        kind = getattr(segment, 'kind', type(segment).__name__)
        if kind not in SEGMENTS or type(segment) is not getattr(geometry, kind.capitalize()):
            return None, f'the path has a {kind} segment (compiled: {", ".join(SEGMENTS)})'
        kinds.append(SEGMENTS[kind][0])
        local.append(len(groups[kind]))
        groups[kind].append(segment_tuple(segment))
    tuples = tuple(tuple(groups[k]) or (segment_tuple(_PLACEHOLDERS[k]()),) for k in SEGMENTS)
    return (np.array(kinds, dtype=np.int64), np.array(local, dtype=np.int64),
            np.array(path.starts, dtype=float),
            np.array([s.length for s in path.segments], dtype=float),
            float(path.length)) + tuples, ''


def evaluate(path, s):
    """((x, y, z, theta, psi, dtheta_ds, cos_theta_dpsi_ds), segment) at arc length s:
    Path3D.evaluate (its locate: bisect_right on the starts, s clamped to [0, L])."""
    kinds, local, starts, lengths, total, lines, arcs, helices = path
    s = min(max(s, 0.0), total)
    index = np.searchsorted(starts, s, side='right') - 1
    index = min(max(index, 0), len(starts) - 1)
    u = min(s - starts[index], lengths[index])
    kind = kinds[index]
    if kind == 0:
        return line_frame(lines[local[index]], u), index
    if kind == 1:
        return arc_frame(arcs[local[index]], u), index
    return helix_frame(helices[local[index]], u), index


# --- The step objects' bookkeeping around the project's maths ---------------------------
Limits = collections.namedtuple('Limits', 'fin_angle_max fin_rate_max prop_speed_max '
                                'prop_accel_max')
actuators_at = method_function(ActuatorLimits.at, 'actuators_at')
ImprovedGains = collections.namedtuple(
    'ImprovedGains', [f.name for f in dataclasses.fields(ilos.ImprovedILOSGains)])
ClassicGains = collections.namedtuple(
    'ClassicGains', [f.name for f in dataclasses.fields(ilos.ClassicILOSGains)])
ProjectedGains = collections.namedtuple(
    'ProjectedGains', [f.name for f in dataclasses.fields(projected_ilos.ProjectedILOSGains)])


def clip_command(limits, prop_speed, stern_plane, rudder):
    """ActuatorLimits.clip_command of a command known finite (its check's message has a
    format numba cannot compile; the loop checks the demands before)."""
    return (actuators.clamp(prop_speed, limits.prop_speed_max),
            actuators.clamp(stern_plane, limits.fin_angle_max),
            actuators.clamp(rudder, limits.fin_angle_max))


def improved_guidance(state, errors, frame, dt, g):
    """ImprovedILOS.step on state (alpha_hat, beta_hat, their rates): (state, reference,
    internals)."""
    (alpha_hat, beta_hat, theta_ed, psi_ed, alpha_dot, beta_dot, k_alpha,
     k_beta) = ilos.improved_ilos_step(state[0], state[1], state[2], state[3], errors.y_e,
                                       errors.z_e, errors.theta_e, dt, g.u_rd, g.k3, g.k4,
                                       g.delta_theta, g.delta_psi, g.delta_z, g.delta_y)
    out = ilos.adaptive_los_output(errors, frame, g, alpha_hat, beta_hat, theta_ed, psi_ed,
                                   alpha_dot, beta_dot, k_alpha, k_beta)
    return (alpha_hat, beta_hat, alpha_dot, beta_dot), out.reference, out.internals


def classic_guidance(state, errors, frame, dt, g):
    """ClassicILOS.step on state (y_int, z_int, their rates): (state, reference,
    internals)."""
    (y_int, z_int, y_int_dot, z_int_dot, theta_ed, theta_ed_dot, psi_ed,
     psi_ed_dot) = ilos.classic_ilos_step(state[0], state[1], state[2], state[3], errors.y_e,
                                          errors.z_e, errors.y_e_dot, errors.z_e_dot,
                                          frame.theta_F, frame.q_F, dt, g.delta_y,
                                          g.sigma_y, g.delta_z, g.sigma_z)
    reference = ilos.reference_from(g.u_rd, theta_ed, theta_ed_dot, psi_ed, psi_ed_dot,
                                    errors, frame)
    return ((y_int, z_int, y_int_dot, z_int_dot), reference,
            (y_int, z_int, errors.x_e, errors.y_e, errors.z_e))


def projected_guidance(state, errors, frame, dt, g):
    """ProjectedILOS.step on state (alpha_hat, beta_hat, their rates): (state, reference,
    internals)."""
    (u_rd, k3, k4, delta_theta, delta_psi, width_z, width_y, lag_theta, lag_psi,
     alpha_bound, beta_bound, margin) = projected_ilos.kernel_gains(g)
    (alpha_hat, beta_hat, theta_ed, psi_ed, alpha_dot, beta_dot, k_alpha,
     k_beta) = projected_ilos.projected_ilos_step(
        state[0], state[1], state[2], state[3], errors.y_e, errors.z_e, errors.theta_e,
        errors.psi_e, errors.u, dt, u_rd, k3, k4, delta_theta, delta_psi, width_z, width_y,
        lag_theta, lag_psi, alpha_bound, beta_bound, margin)
    out = ilos.adaptive_los_output(errors, frame, g, alpha_hat, beta_hat, theta_ed, psi_ed,
                                   alpha_dot, beta_dot, k_alpha, k_beta)
    return (alpha_hat, beta_hat, alpha_dot, beta_dot), out.reference, out.internals


GUIDANCE = {   # law: (its class, step, its gains' named tuple, its states' attributes)
    'improved_ilos': (ilos.ImprovedILOS, improved_guidance, ImprovedGains,
                      ('alpha_hat', 'beta_hat')),
    'classic_ilos': (ilos.ClassicILOS, classic_guidance, ClassicGains, ('y_int', 'z_int')),
    'projected_ilos': (projected_ilos.ProjectedILOS, projected_guidance, ProjectedGains,
                       ('alpha_hat', 'beta_hat')),
}


def round_trip(phi, theta, psi):
    """Euler angles through the quaternion of a message and back (auv_batch.batch's
    odometry_round_trip and target_round_trip)."""
    x, y, z, w = frames.euler_to_quaternion(phi, theta, psi)
    return frames.quaternion_to_euler(x, y, z, w)


def measured(x, vc0):
    """The truth of plant state x as the nodes read it: (nu_r, nu, eta through the
    odometry's quaternion) (Plant.output, odometry_round_trip)."""
    nu_r = (x[6], x[7], x[8], x[9], x[10], x[11])
    uc = plant_module.body_current((x[0], x[1], x[2], x[3], x[4], x[5]), vc0)
    nu = (nu_r[0] + uc[0], nu_r[1] + uc[1], nu_r[2] + uc[2], nu_r[3], nu_r[4], nu_r[5])
    phi, theta, psi = round_trip(x[3], x[4], x[5])
    return nu_r, nu, (x[0], x[1], x[2], phi, theta, psi)


def target_step(path, state, eta, u_r, dt, k1, k2):
    """VirtualTarget.step (start at s0, no loop) on state (s, d_x_hat, s rate, d_x_hat
    rate, at the end): (state, (x, y, z), theta_F, psi_F, q_F, r_F, u_F, errors,
    segment)."""
    s, d_x_hat, s_rate, d_rate, at_end = state
    s += dt * s_rate
    d_x_hat += dt * d_rate
    length = path[4]
    if s >= length:
        s = length
        at_end = True
    elif s < 0.0:
        s = 0.0
    (x, y, z, theta_F, psi_F, dtheta_ds, cos_dpsi_ds), segment = evaluate(path, s)
    position = (x, y, z)
    errors = virtual_target.tracking_errors(eta, position, theta_F, psi_F)
    u_law = virtual_target.target_speed(u_r, errors[4], errors[3], errors[0], d_x_hat, k2)
    if at_end or (s <= 0.0 and u_law < 0.0):
        u_F, d_rate = 0.0, 0.0
    else:
        u_F, d_rate = u_law, k1 * errors[0]
    return ((s, d_x_hat, u_F, d_rate, at_end), position, theta_F, psi_F,
            u_F * dtheta_ds, u_F * cos_dpsi_ds, u_F, errors, segment)


def mission_end(at_end, errors, end, dt, band, end_timeout):
    """MissionTarget's watch of the end on end = (complete, waiting s or -1, distance,
    within, waited): complete once the vehicle is within `band` of the end, or
    `end_timeout` s after the target got there."""
    complete, waiting = end[0], end[1]
    if not at_end or complete:
        return end
    waited = 0.0 if waiting < 0.0 else waiting + dt
    distance = math.sqrt(errors[0] ** 2 + errors[1] ** 2 + errors[2] ** 2)   # end_distance
    within = distance <= band
    if within or waited >= end_timeout - TIME_SLACK:
        return True, -1.0, distance, 1.0 if within else 0.0, waited
    return False, waited, end[2], end[3], end[4]


def plant_step(x, act, command, k, plant, period, n_sub, h):
    """Plant.step (FastPlant's RK4) from instant k with the autopilot's command:
    (x, actuators, 0) or, when the state leaves the model, (x, act, -1) with x[4] the
    pitch or (x, act, -2) and the time it became non-finite in x[0]."""
    _, _, vc, coeffs, coeff_index, limits, rates, gains = plant
    target = clip_command(limits, command[3], command[4], command[5])
    vc0 = (vc[k, 0], vc[k, 1], vc[k, 2])
    ac = ((vc[k + 1, 0] - vc0[0]) / period, (vc[k + 1, 1] - vc0[1]) / period,
          (vc[k + 1, 2] - vc0[2]) / period)
    stages = fast_plant.actuator_stages(act, target, rates, gains, vc0, ac, h, n_sub)
    i = 0
    while i < n_sub:   # a run of substeps with the same coefficients in one call
        j = i + 1
        while j < n_sub and coeff_index[k, j] == coeff_index[k, i]:
            j += 1
        x, bad = fast_plant.rk4_substeps(x, coeffs[coeff_index[k, i]],
                                         stages[2 * i:2 * j + 1], h, j - i)
        if bad >= 0:
            if not abs(x[4]) < fast_plant.THETA_LIMIT:
                return x, act, -1
            x[0] = k * period + (i + bad) * h + h
            return x, act, -2
        i = j
    return x, actuators_at(limits, act, target, period), 0


def store(rows, k, x, nu, target, reference, internals, command, act, path_length):
    """The instant's row of every array BatchResult holds (BatchRun._loop's appends)."""
    (t_row, eta_row, nu_r_row, errors_row, s_row, act_row, cmd_row, nu_row, target_row,
     ref_row, internals_row, flow_row, wrench_row, pose_row) = rows
    (tstate, position, theta_Fm, psi_Fm, q_F, r_F, u_F, errors, segment, stamp_ns) = target
    t_row[k] = stamp_ns * 1e-9
    for j in range(6):
        eta_row[k, j] = x[j]
        nu_r_row[k, j] = x[6 + j]
        nu_row[k, j] = nu[j]
    for j in range(5):
        errors_row[k, j] = errors[j]
    for j in range(3):
        act_row[k, j] = act[j]
        cmd_row[k, j] = command[3 + j]
        wrench_row[k, j] = command[j]
        pose_row[k, j] = position[j]
    s_row[k] = tstate[0]
    target_row[k, 0], target_row[k, 1], target_row[k, 2] = u_F, q_F, r_F
    target_row[k, 3], target_row[k, 4], target_row[k, 5] = segment, path_length, tstate[1]
    for j in range(11):
        ref_row[k, j] = reference[j]
    for j in range(len(internals)):
        internals_row[k, j] = internals[j]
    flow_row[k, 0], flow_row[k, 1] = plant_module.flow_angles(nu[0], nu[1], nu[2])
    pose_row[k, 3], pose_row[k, 4] = theta_Fm, psi_Fm


def inputs_finite(eta, nu_r, errors, frame):
    """0 when the autopilot's and the guidance's inputs are usable (ilos.check_inputs,
    kernel_law.check_inputs), else -4 (guidance) or -3 (autopilot)."""
    if not (math.isfinite(errors.x_e + errors.y_e + errors.z_e + errors.theta_e
                          + errors.psi_e + errors.y_e_dot + errors.z_e_dot + errors.u
                          + frame.q_F + frame.r_F)
            and abs(frame.theta_F) <= ilos.MAX_PATH_ELEVATION):
        return -4
    if not (math.isfinite(eta[0] + eta[1] + eta[2] + eta[3] + eta[4] + eta[5] + nu_r[0]
                          + nu_r[1] + nu_r[2] + nu_r[3] + nu_r[4] + nu_r[5])
            and abs(math.cos(eta[4])) >= 1e-3):
        return -3
    return 0


def thrust_mapping(thrust, estimate, mapping, u_r, prop_previous, k, dt):
    """AdaptiveThrustLaw.step's estimate before its law's step, when `thrust` (on,
    estimator's model, settings, the model's K) is on: (estimate, the mapping with the
    thrust coefficient k_hat K); else (estimate, mapping) as they are."""
    on, model, settings, coefficient = thrust
    if not on:
        return estimate, mapping
    if k == 0:   # no previous command: the filters start at this instant
        estimate = thrust_map.thrust_gain_step(estimate, u_r, 0.0, 0.0, model, settings)
    else:
        estimate = thrust_map.thrust_gain_step(estimate, u_r, prop_previous, dt, model,
                                               settings)
    return estimate, (estimate[6] * coefficient,) + mapping[1:]


GUIDE = KERNEL = None   # the laws' steps: each loop's own (closed_loop)


def loop_template(path, settings, plant, laws, rows):
    """The run, instant by instant (BatchRun._loop; GUIDE and KERNEL are the laws' steps
    of this loop). Returns (rows, status, end): status 1 complete, 2 duration, -1 the
    pitch beyond the limit, -2 a non-finite plant state, -3 the autopilot's inputs, -4
    the guidance's, -5 the autopilot's demands; end (complete, waiting, distance,
    within, waited) of mission_end, or for status -1 / -2 the pitch / time in [2]."""
    (period_ns, period, duration, stop_on_complete, band, end_timeout, k1, k2, n_sub, h,
     demand_at) = settings
    x, act = plant[0], plant[1]
    tstate, gstate, ggains, astate, kgains, model, mapping, estimate, thrust = laws
    end = (False, -1.0, 0.0, 0.0, 0.0)
    command = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    for k in range(len(rows[0])):
        stamp_ns = k * period_ns
        dt = 0.0 if k == 0 else (stamp_ns - (k - 1) * period_ns) * 1e-9
        step_dt = dt if dt <= period * (1.0 + SLACK) else period   # StepLimit
        nu_r, nu, eta = measured(x, (plant[2][k, 0], plant[2][k, 1], plant[2][k, 2]))
        (tstate, position, theta_F, psi_F, q_F, r_F, u_F, errors,
         segment) = target_step(path, tstate, eta, nu_r[0], step_dt, k1, k2)
        end = mission_end(tstate[4], errors, end, dt, band, end_timeout)
        _, theta_Fm, psi_Fm = round_trip(0.0, theta_F, psi_F)
        g_errors, frame = error_rates.guidance_inputs(eta, nu, position, theta_Fm, psi_Fm,
                                                      u_F, q_F, r_F)
        status = inputs_finite(eta, nu_r, g_errors, frame)
        if status < 0:
            return k, status, end
        gstate, reference, internals = GUIDE(gstate, g_errors, frame, step_dt, ggains)
        estimate, mapping = thrust_mapping(thrust, estimate, mapping, nu_r[0], command[3],
                                           k, dt)
        astate, command, a_internals = KERNEL(astate, reference, eta, nu_r, dt, kgains,
                                              model, mapping)
        if not math.isfinite(a_internals[demand_at[0]] + a_internals[demand_at[1]]
                             + a_internals[demand_at[2]]):
            return k, -5, end
        store(rows, k, x, nu, (tstate, position, theta_Fm, psi_Fm, q_F, r_F, u_F, errors,
                               segment, stamp_ns), reference, internals, command, act,
              path[4])
        if end[0] and stop_on_complete:
            return k + 1, 1, end
        if k * period >= duration - 1e-9:
            return k + 1, 2, end
        x, act, status = plant_step(x, act, command, k, plant, period, n_sub, h)
        if status < 0:
            return k + 1, status, (end[0], end[1], x[4] if status == -1 else x[0], 0.0, 0.0)
    return len(rows[0]), 2, end


_LOOPS = {}


def closed_loop(guidance_law, kernel):
    """The compiled loop of a guidance law (GUIDANCE's key) and an autopilot kernel."""
    key = (guidance_law, kernel)
    if key not in _LOOPS:
        _LOOPS[key] = compiled(with_globals(
            loop_template, f'closed_loop_{guidance_law}_{kernel.__name__}',
            GUIDE=GUIDANCE[guidance_law][1], KERNEL=kernel))
    return _LOOPS[key]


# --- A run ---------------------------------------------------------------------------
MAX_INSTANTS = 200_000   # the rows allocated before a run: about 100 MB at this size


def not_compiled(run, stop_on_complete):
    """Why BatchRun `run` cannot run compiled ('' when it can)."""
    plant = run.plant
    checks = (
        (plant.config.model != 'coupled', f'plant.model is {plant.config.model}'),
        (run.command_input != 'actuator', f'plant.command_input is {run.command_input}'),
        (run.sensors is not None, 'the plant\'s sensor model is on'),
        (not isinstance(plant.current, (ConstantCurrent, GaussMarkovCurrent)),
         f'the current is a {type(plant.current).__name__}'),
        (any(s.navigation is not None for s in (run.path_step, run.guidance_step,
                                                run.autopilot_step)),
         'a node\'s navigation filter is on'),
        (run.guidance.LAW not in GUIDANCE
         or type(run.guidance) is not GUIDANCE[run.guidance.LAW][0],
         f'the guidance law {run.guidance.LAW} has no compiled form (compiled: '
         f'{", ".join(GUIDANCE)})'),
        (kernel_law(run.autopilot) is None,
         f'the autopilot law {getattr(run.autopilot, "LAW", run.autopilot)} is not a '
         'KernelLaw (no kernel to compile)'),
        (isinstance(run.autopilot, AdaptiveThrustLaw)
         and run.autopilot.estimator.state != thrust_map.INITIAL_STATE,
         'the adaptive thrust map was stepped before'),
        (run.target.loiter is not None or run.target.complete or run.target.steps is None,
         'the path\'s target was stepped before'),
        (run.target.path_target.start != 'path_start' or
         run.target.path_target.loop_from is not None,
         f'target.start is {run.target.path_target.start}'),
        (not stop_on_complete, 'the run goes on after the path\'s end (compiled: '
         'runner.stop_at_path_end true)'),
        (run.duration / plant.config.control_period > MAX_INSTANTS,
         f'runner.duration is more than {MAX_INSTANTS} control instants (the compiled '
         'loop holds its rows for the whole duration)'),
    )
    for failed, reason in checks:
        if failed:
            return reason
    return path_tuple(run.target.path_target.path)[1]


def _rows(size, internals):
    """The arrays the compiled loop fills, in its order."""
    return (np.zeros(size), np.zeros((size, 6)), np.zeros((size, 6)), np.zeros((size, 5)),
            np.zeros(size), np.zeros((size, 3)), np.zeros((size, 3)), np.zeros((size, 6)),
            np.zeros((size, 6)), np.zeros((size, 11)), np.zeros((size, internals)),
            np.zeros((size, 2)), np.zeros((size, 3)), np.zeros((size, 5)))


def _plant_inputs(plant, size):
    """The plant's part of the compiled loop's arguments: the state, the actuators, the
    current at every instant (its own samples, drawn now), the coefficient sets of the
    uncertainty schedule and which one each RK4 substep uses."""
    vc = np.empty((size + 1, 3))
    vc[0] = plant.vc
    if isinstance(plant.current, ConstantCurrent):   # its next() is the same sample
        vc[1:] = plant.current.next()
    else:
        for k in range(1, size + 1):
            vc[k] = plant.current.next()
    substep_times = (np.arange(size)[:, None] * plant.config.control_period
                     + (np.arange(plant.n_sub) * plant.h)[None, :])
    schedule = plant.schedule
    interval = np.maximum(np.searchsorted(schedule.times, substep_times, side='right') - 1, 0)
    multipliers = sorted(set(schedule.multipliers))
    coeffs = tuple(tuple(plant.model_for(m)[1]) for m in multipliers)
    which = np.array([multipliers.index(m) for m in schedule.multipliers], dtype=np.int64)
    limits = plant.limits
    return (np.array(plant.x, dtype=float), tuple(plant.act), vc, coeffs,
            which[interval], Limits(limits.fin_angle_max, limits.fin_rate_max,
                                    limits.prop_speed_max, limits.prop_accel_max),
            (limits.prop_accel_max, limits.fin_rate_max, limits.fin_rate_max),
            propeller.gains_rad_s(plant.vehicle))


def kernel_law(autopilot):
    """The KernelLaw an autopilot steps (the adaptive thrust map's law), or None."""
    law = autopilot.law if isinstance(autopilot, AdaptiveThrustLaw) else autopilot
    return law if isinstance(law, KernelLaw) else None


def _law_inputs(run):
    """The laws' part: the target's, the guidance's and the autopilot's states and gains,
    the thrust estimate and its settings (off: the adaptive thrust map is not there)."""
    target = run.target.path_target
    _, _, gains_tuple, states = GUIDANCE[run.guidance.LAW]
    law = run.guidance
    gains = gains_tuple(*(float(getattr(law.gains, f)) for f in gains_tuple._fields))
    autopilot = kernel_law(run.autopilot)
    estimator = getattr(run.autopilot, 'estimator', None)
    if estimator is None:
        thrust = (False, autopilot.model, (1.0, 1.0, 1.0, 1.0, 1.0), 1.0)
        estimate = thrust_map.INITIAL_STATE
    else:
        thrust = (True, estimator.model, estimator.settings, estimator.coefficient)
        estimate = estimator.state
    return ((target.s, target.d_x_hat, 0.0, 0.0, False),
            tuple(float(getattr(law, s)) for s in states) + (0.0, 0.0), gains,
            autopilot.state, autopilot.kernel_gains, autopilot.model,
            autopilot.mapping.constants(), estimate, thrust)


def _error(status, detail, k, period):
    """The exception BatchRun's steps raise for the compiled loop's error `status`
    (detail: the pitch, or the time the state became non-finite)."""
    if status == -1:
        try:
            check_pitch(detail)
        except Exception as error:  # AttitudeSingularityError, as the plant raises it
            return error
    if status == -2:
        return FloatingPointError(f'plant state became non-finite at t = {detail} s')
    what = {-3: 'autopilot: eta or nu_r has non-finite values or the pitch is at +-90 deg',
            -4: 'guidance: an input is not finite or the path is too steep',
            -5: 'actuator mapping: a demand is not finite'}[status]
    return ValueError(f'{what} (at t = {k * period:.1f} s)')


def run_compiled(scenario, plant_vehicle=None, stop_on_complete=None, catch=()):
    """One run of `scenario` as BatchRun(scenario, plant_vehicle, fast=True).run(
    stop_on_complete, catch) would make it: (BatchResult, note); note '' when the
    compiled loop ran it, else why the Python steps (BatchRun) ran it.
    `stop_on_complete`: None = runner.stop_at_path_end."""
    if stop_on_complete is None:
        stop_on_complete = bool(scenario.runner['stop_at_path_end'])
    run = BatchRun(scenario, plant_vehicle=plant_vehicle, fast=True)
    reason = not_compiled(run, stop_on_complete)
    if not reason:
        try:
            return compiled_result(run, stop_on_complete, catch), ''
        except (NumbaError, UnsupportedBytecodeError) as error:   # a kernel numba cannot
            # compile (numba's bytecode error is not one of its NumbaErrors)
            first = str(error).strip().splitlines()[0]
            reason = f'the laws\' kernels do not compile ({type(error).__name__}: {first})'
            run = BatchRun(scenario, plant_vehicle=plant_vehicle, fast=True)  # fresh states
    return run.run(stop_on_complete, catch), f'the Python steps (BatchRun): {reason}'


def compiled_result(run, stop_on_complete=True, catch=()):
    """The BatchResult of BatchRun `run` (not_compiled(run) == '') by the compiled loop."""
    period = run.plant.config.control_period
    size = int(math.ceil(run.duration / period)) + 2
    law = run.guidance
    rows = _rows(size, len(law.INTERNAL_FIELDS))
    autopilot = kernel_law(run.autopilot)
    autopilot.check(period)
    demand_at = tuple(autopilot.INTERNAL_FIELDS.index(f'{name}_tau_demand') for name in 'XMN')
    target = run.target
    settings = (run.period_ns, period, run.duration, bool(stop_on_complete), target.end_band,
                target.end_timeout, target.path_target.k1, target.path_target.k2,
                run.plant.n_sub, run.plant.h, demand_at)
    path, _ = path_tuple(target.path_target.path)
    loop = closed_loop(law.LAW, type(autopilot).KERNEL)
    n, status, detail = loop(path, settings, _plant_inputs(run.plant, size),
                             _law_inputs(run), rows)
    names = ('t', 'eta', 'nu_r', 'errors', 's', 'actuators', 'commands')
    arrays = dict(zip(names, (r[:n] for r in rows[:7])))
    extra = dict(zip(('nu', 'target', 'reference', 'internals', 'flow', 'wrench',
                      'target_pose'), (r[:n] for r in rows[7:])))
    extra['internal_fields'] = tuple(law.INTERNAL_FIELDS)
    extra['actuator_ranges'] = run.actuator_ranges()
    error, end = '', ''
    if status < 0:
        exc = _error(status, detail[2], n, period)
        if not isinstance(exc, catch):
            raise exc
        error = f'{type(exc).__name__}: {exc}'
    elif status == 1:
        end = end_report(detail[2], target.end_band)[2]
    return BatchResult(complete=status == 1, status={1: 'complete', 2: 'duration'}.get(
        status, 'error'), extra=extra, error=error, end=end, **arrays)


def main(argv=None):
    parser = argparse.ArgumentParser(prog='python -m auv_batch.compiled_loop',
                                     description=description(__doc__))
    parser.add_argument('scenario', nargs='*', help='scenario parameter file(s), applied in '
                        'order (default: the paper, method 1)')
    args = parser.parse_args(argv)
    try:
        scenario = load_scenario(args.scenario or None)
    except ConfigError as error:
        print(f'error: {error}', file=sys.stderr)
        return 2
    start = time.process_time()
    result, note = run_compiled(scenario)
    first = time.process_time() - start
    start = time.process_time()
    result, note = run_compiled(scenario)
    again = time.process_time() - start
    start = time.process_time()
    reference = BatchRun(scenario, fast=True).run(bool(scenario.runner['stop_at_path_end']))
    python = time.process_time() - start
    n = min(len(result.t), len(reference.t))
    gap = float(np.max(np.abs(result.eta[:n, :3] - reference.eta[:n, :3]))) if n else 0.0
    print(f'{scenario.name}: {result.status} at t = {result.t[-1]:.1f} s '
          f'({note or "compiled loop"}); CPU: first run {first:.3f} s (with the cache load '
          f'or the compile), then {again * 1e3:.1f} ms against BatchRun --fast '
          f'{python * 1e3:.0f} ms ({python / again:.0f}x); largest position difference '
          f'{gap:.2e} m over {n} instants')
    return 0


if __name__ == '__main__':
    # run as the imported module: the compiled functions' cache holds its named tuples'
    # classes by module (those of __main__ would not match in the next process)
    from auv_batch.compiled_loop import main as module_main
    sys.exit(module_main())
