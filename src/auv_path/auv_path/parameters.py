"""The path node's parameters to core objects, and their check for a scenario loader.

`values` are a node's flat parameters (dotted names, as config/path.yaml gives them under
``path: ros__parameters``, with u_rd and vehicle.* of ``/**``). Errors are ConfigError
(or ValueError from VirtualTarget) naming the key and, for the path, the waypoint
(1-based).
"""

from typing import NamedTuple

from auv_common.mission import MissionEnd
from auv_common.params import ConfigError, vehicle_from_parameters
from auv_common.schema import POSITIVE, STR, Schema, Spec
from auv_path.envelope import Envelope
from auv_path.feasibility import MODES, check_mode, check_path, maneuver_limits
from auv_path.fitting import fit_path
from auv_path.geometry import Path3D
from auv_path.mission_target import MissionTarget, check_end_timeout
from auv_path.time_step import check_period
from auv_path.virtual_target import START_MODES, VirtualTarget
from auv_path.waypoint_path import path_from_parameters

# The path node's parameters whose checks are the schema's (the path's geometry, the
# fit and the feasibility check their own: waypoint_path, fitting, feasibility).
PARAMETERS = Schema({
    'path.sample_spacing': Spec('spacing of the poses of the published nav_msgs/Path', 'm',
                                **POSITIVE),
    'path.feasibility': Spec("at start, a path the vehicle cannot hold at u_rd: 'warn' (log) "
                             "or 'refuse' (do not start)", kind=STR, choices=MODES),
    'target.k1': Spec('adaptive gain of (7): d_x_hat rate = k1 x_e', '1/s^2', low=0.0),
    'target.k2': Spec('along-track gain of (7)', '1/s', **POSITIVE),
    'target.start': Spec('initial target: path_start (at target.s0) or nearest (to the '
                         'vehicle)', kind=STR, choices=START_MODES),
    'target.end_band': Spec('the path is complete when the vehicle is within this distance '
                            'of the path end (the target holds at the end until then)', 'm',
                            **POSITIVE),
})


class FittedPath(NamedTuple):
    """The path the node's parameters make (`path`, a Path3D) and what fitting it to the
    vehicle changed (`changes`, a tuple of sentences; empty: the path as given, or
    path.fit_to_vehicle off)."""

    path: Path3D
    changes: tuple


def path_and_target(values):
    """(FittedPath, VirtualTarget) from the node's parameters; the path fitted to the
    vehicle with path.fit_to_vehicle."""
    PARAMETERS.check(values)   # the callers name the source (path: ...)
    fitted = fitted_path(values)
    target = VirtualTarget(fitted.path, values['target.k1'], values['target.k2'],
                           s0=values['target.s0'], start=values['target.start'])
    return fitted, target


def mission_target(values, source='path'):
    """(Path3D, auv_path.mission_target.MissionTarget) from the node's parameters: the
    path and target of fitted_mission_target, for a caller that does not report the fit
    (the batch runner)."""
    fitted, target = fitted_mission_target(values, source)
    return fitted.path, target


def fitted_mission_target(values, source='path'):
    """(FittedPath, auv_path.mission_target.MissionTarget) from the node's parameters: the
    target of path_and_target with the mission's end (mission.*), the longest step it
    integrates (control_period) and the path's end (target.end_band,
    target.end_timeout). The path node and the batch runner build it alike. ConfigError
    naming a bad key."""
    fitted, target = path_and_target(values)
    try:
        period = check_period(values['control_period'])
        timeout = check_end_timeout(values['target.end_timeout'])
    except ValueError as error:
        raise ConfigError(str(error)) from None
    return fitted, MissionTarget(target, MissionEnd.from_parameters(values, source),
                               period=period, end_band=values['target.end_band'],
                               end_timeout=timeout)


def fitted_path(values):
    """The FittedPath of the parameters: fitted to the vehicle (vehicle.* at u_rd,
    auv_path.fitting) with path.fit_to_vehicle: true, else as given (no changes).
    ConfigError for a bad path.fit_to_vehicle or path.fit_margin."""
    fit = values['path.fit_to_vehicle']
    if not isinstance(fit, bool):
        raise ConfigError(f'path.fit_to_vehicle: must be true or false, got {fit!r}')
    if not fit:
        return FittedPath(path_from_parameters(values), ())
    limits = maneuver_limits(vehicle_from_parameters(values, 'path'), values['u_rd'])
    path, changes, _ = fit_path(values, limits)
    return FittedPath(path, tuple(changes))


def check_feasibility(values, path):
    """The start-up check of `path` against the vehicle (vehicle.*) at u_rd in a current
    of up to path.feasibility_current (auv_path.feasibility): the findings' messages
    (empty: feasible), or, with path.feasibility: refuse, a ConfigError naming them."""
    mode = check_mode(values['path.feasibility'])
    limits = maneuver_limits(vehicle_from_parameters(values, 'path'), values['u_rd'])
    current = values['path.feasibility_current']
    messages = [finding.message(limits, current)
                for finding in check_path(path, limits, current)]
    if messages and mode == 'refuse':
        raise ConfigError('path.feasibility: refuse: the path asks more than the vehicle '
                          'holds: ' + '; '.join(messages))
    return messages


def check_path_parameters(values):
    """The path node's checks of its path (auv_path.path_node.check_parameters makes
    them all), returning (the fit's changes, the feasibility warnings): what a command
    line prints about the path. ConfigError / ValueError if the parameters cannot make a
    path and a target, or (path.feasibility: refuse) the path is not feasible."""
    fitted, _ = fitted_mission_target(values)
    Envelope.from_parameters(values, 'path')
    return list(fitted.changes), check_feasibility(values, fitted.path)
