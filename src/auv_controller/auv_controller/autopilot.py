"""Build an autopilot from the node's flat parameters (no ROS here): the registry of
the autopilot laws behind the node's and the batch runner's `law` parameter
(config/autopilot.yaml).

A law is one module (its gains and its law class, auv_controller.law_protocol), one
entry in REGISTRY (or `register` at run time) and its section in config/autopilot.yaml.
The node and the batch runner make a law only through `make_autopilot`.
"""

from dataclasses import dataclass

from auv_common.params import ConfigError
from auv_common.registry import Registry
from auv_common.schema import number
from auv_controller.actuators import ActuatorMapping
from auv_controller.basmc import BASMC, BASMCGains
from auv_controller.basmc_aware import AwareBASMC, AwareGains
from auv_controller.pid import PIDAutopilot, PIDGains
from auv_controller.thrust_map import AdaptiveThrustLaw, ThrustGainEstimator

def _number(params, key, source):
    if key not in params:
        raise ConfigError(f'{source}: missing parameter {key}')
    return number(params[key], f'{source}: {key}')


def actuator_mapping_from(params, vehicle, source='autopilot'):
    """ActuatorMapping from actuators.reverse_thrust (bool) and actuators.min_speed (m/s)."""
    reverse = params.get('actuators.reverse_thrust')
    if not isinstance(reverse, bool):
        raise ConfigError(f'{source}: actuators.reverse_thrust must be true or false, '
                          f'got {reverse!r}')
    try:
        return ActuatorMapping(vehicle, reverse,
                               _number(params, 'actuators.min_speed', source))
    except ValueError as error:
        raise ConfigError(f'{source}: {error}') from None


def basmc_gains_from(params, source='autopilot'):
    """BASMCGains from the basmc.* parameters."""
    return BASMCGains.from_parameters(params, source)


def aware_gains_from(params, source='autopilot'):
    """AwareGains from the basmc_aware.* parameters and control_period."""
    return AwareGains.from_parameters(params, source)


def pid_gains_from(params, source='autopilot'):
    """PIDGains from the pid.* parameters."""
    return PIDGains.from_parameters(params, source)


@dataclass(frozen=True)
class LawEntry:
    """One registered autopilot law: `gains` (its gains class), `gains_from(params,
    source)` (the gains from the flat parameters), `law` (an AutopilotLaw class, made as
    law(gains, vehicle, mapping)), `section` (the prefix of its parameters in
    config/autopilot.yaml) and `summary` (one line for the `law` parameter)."""

    gains: type
    gains_from: object
    law: type
    section: str
    summary: str


REGISTRY = Registry('autopilot', {
    'basmc': LawEntry(BASMCGains, basmc_gains_from, BASMC, 'basmc',
                      'the BASMC (10)-(12), method 1'),
    'pid': LawEntry(PIDGains, pid_gains_from, PIDAutopilot, 'pid',
                    'the PID baseline, method 2'),
    'basmc_aware': LawEntry(AwareGains, aware_gains_from, AwareBASMC, 'basmc_aware',
                            'the actuator-aware BASMC (docs/autopilot.md)'),
})
LAWS = REGISTRY.builtin   # the laws of the package (REGISTRY may gain more at run time)


register = REGISTRY.register       # (name, LawEntry); ValueError if the name is taken
unregister = REGISTRY.unregister


def law_entry(law, source='autopilot'):
    """The LawEntry of `law`; ConfigError (one line, naming the registered laws) else."""
    return REGISTRY.entry(law, source)


def make_autopilot(law, params, vehicle, source='autopilot'):
    """The autopilot of `law` (a REGISTRY name) from flat parameters (the names of
    the node's schema: auv_controller.autopilot_node.PARAMETERS) and the nominal
    VehicleParams. ConfigError names a bad key."""
    entry = law_entry(law, source)
    mapping = actuator_mapping_from(params, vehicle, source)
    made = entry.law(entry.gains_from(params, source), vehicle, mapping)
    return adaptive_thrust_from(params, made, vehicle, source)


def adaptive_thrust_from(params, law, vehicle, source='autopilot'):
    """`law` with the adaptive thrust map (auv_controller.thrust_map) if
    actuators.thrust_adaptation is true, else `law` itself."""
    on = params.get('actuators.thrust_adaptation')
    if not isinstance(on, bool):
        raise ConfigError(f'{source}: actuators.thrust_adaptation must be true or false, '
                          f'got {on!r}')
    if not on:
        return law
    try:
        estimator = ThrustGainEstimator(
            vehicle, law.mapping, *(_number(params, f'actuators.{k}', source) for k in (
                'thrust_adaptation_window', 'thrust_filter_time', 'thrust_gain_min',
                'thrust_gain_max')))
    except ValueError as error:
        if isinstance(error, ConfigError):
            raise
        raise ConfigError(f'{source}: {error}') from None
    return AdaptiveThrustLaw(law, estimator)
