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
from auv_path.feasibility import MODES, check_mode, check_path, maneuver_limits, measured
from auv_path.fitting import fit_path
from auv_path.geometry import Path3D
from auv_path.measured import measured_limits, read_table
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
    'path.feasibility_current_margin': Spec(
        'added to path.feasibility_current for the check and the fit', 'm/s', low=0.0),
    'path.maneuvering_table': Spec(
        "an identified vehicle file whose '# maneuvering.*' table gives the feasibility "
        "limits at u_rd ('': the model's, from vehicle.*)", kind=STR),
    'target.end_band': Spec('the path is complete when the vehicle is within this distance '
                            'of the path end (the target holds at the end until then)', 'm',
                            **POSITIVE),
})


class MissionCurrent(NamedTuple):
    """The current (m/s, from behind) the feasibility check and the fit allow for, and
    `source`, the words saying which current and margin it is."""

    speed: float
    source: str


def mission_current(values):
    """The MissionCurrent of the parameters: path.feasibility_current (the mission's
    current: a scenario's plant current at most, the scenario loader checks it) plus
    path.feasibility_current_margin. ConfigError where the sum is not below u_rd."""
    given = values['path.feasibility_current']
    margin = values['path.feasibility_current_margin']   # >= 0: the Specs' checks
    current = MissionCurrent(float(given) + float(margin),
                             f'path.feasibility_current {given:g} m/s + margin '
                             f'{margin:g} m/s')
    if not current.speed < values['u_rd']:
        raise ConfigError(f'path.feasibility_current: {current.source} = '
                          f'{current.speed:.3g} m/s is not below u_rd = {values["u_rd"]:g} '
                          'm/s: the vehicle cannot hold a path against it')
    return current


def current_mismatch(plant_current, values):
    """'' or the sentence saying that a plant's current of `plant_current` m/s (its
    magnitude) is more than the path.feasibility_current the path is checked and fitted
    against, naming both and the key to set."""
    given = values['path.feasibility_current']
    if plant_current <= given + 1e-9:
        return ''
    return (f"path.feasibility_current: the plant's current is {plant_current:.3g} m/s, "
            f'more than the {given:g} m/s the path is checked and fitted against: set '
            f'path.feasibility_current to at least {plant_current:.3g}')


def vehicle_limits(values):
    """The ManeuverLimits at u_rd the path is checked and fitted against: measured (the
    table of the file path.maneuvering_table, interpolated at u_rd: auv_path.measured)
    where that names a file, else the model's steady states of vehicle.*
    (auv_path.feasibility). ConfigError naming the file when it cannot be read, has no
    table, or its speeds do not cover u_rd."""
    model = maneuver_limits(vehicle_from_parameters(values, 'path'), values['u_rd'])
    name = values['path.maneuvering_table']
    if not name:
        return model
    where = f'path.maneuvering_table: {name}'
    try:
        with open(name, encoding='utf-8') as stream:
            table = read_table(stream.read())
    except OSError as error:
        raise ConfigError(f'{where}: cannot read: {error.strerror}') from None
    if not table:
        raise ConfigError(f"{where}: has no '# maneuvering.*' table (identify writes it)")
    try:
        figures = measured_limits(table, model.u_rd)
    except (ValueError, KeyError, TypeError) as error:
        raise ConfigError(f'{where}: {error}') from None
    speeds = ', '.join(f'{float(v):g}' for v in table['speeds'])
    return measured(model, figures, f'the table of {name} (speeds {speeds} m/s)')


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
    """The FittedPath of the parameters: fitted to the vehicle (vehicle_limits at u_rd,
    over ground in mission_current; auv_path.fitting) with path.fit_to_vehicle: true,
    else as given (no changes); a fit that changed the path says which current it used.
    ConfigError for a bad path.fit_to_vehicle or path.fit_margin."""
    fit = values['path.fit_to_vehicle']
    if not isinstance(fit, bool):
        raise ConfigError(f'path.fit_to_vehicle: must be true or false, got {fit!r}')
    if not fit:
        return FittedPath(path_from_parameters(values), ())
    current = mission_current(values)
    path, changes, _ = fit_path(values, vehicle_limits(values), current.speed)
    if changes:
        water = (f'over ground in a {current.speed:.3g} m/s current' if current.speed > 0.0
                 else 'in still water')
        changes.append(f'fitted {water} ({current.source})')
    return FittedPath(path, tuple(changes))


def check_feasibility(values, path):
    """The start-up check of `path` against the vehicle (vehicle_limits) at u_rd in the
    mission's current (mission_current; auv_path.feasibility): the findings' messages
    (empty: feasible), or, with path.feasibility: refuse, a ConfigError naming them."""
    mode = check_mode(values['path.feasibility'])
    limits = vehicle_limits(values)
    current = mission_current(values)
    messages = [finding.message(limits, current.speed, current.source)
                for finding in check_path(path, limits, current.speed)]
    if messages and mode == 'refuse':
        raise ConfigError('path.feasibility: refuse: the path asks more than the vehicle '
                          'holds: ' + '; '.join(messages))
    return messages


def feasibility_basis(values):
    """What the check and the fit hold the path to, in words: the limits (measured or
    the model's, vehicle_limits) and the current (mission_current), for the node's
    start-up log."""
    current = mission_current(values)
    water = (f'in a {current.speed:.3g} m/s current' if current.speed > 0.0
             else 'in still water')
    return (f'the vehicle {vehicle_limits(values).describe()} through the water; over '
            f'ground {water} ({current.source})')


def check_path_parameters(values):
    """The path node's checks of its path (auv_path.path_node.check_parameters makes
    them all), returning (the fit's changes, the feasibility warnings): what a command
    line prints about the path. ConfigError / ValueError if the parameters cannot make a
    path and a target, or (path.feasibility: refuse) the path is not feasible."""
    fitted, _ = fitted_mission_target(values)
    Envelope.from_parameters(values, 'path')
    return list(fitted.changes), check_feasibility(values, fitted.path)
