"""The autopilot's output of one instant."""

from types import MappingProxyType
from typing import Mapping, NamedTuple


class Command(NamedTuple):
    """Generalized force and actuator commands of one instant.

    X_tau (N), M_tau, N_tau (N m) are what the actuator commands produce by the mapping's
    model (the saturated force, equal to the law's demand when nothing saturates);
    prop_speed in rad/s (joint 'propeller'), stern_plane and rudder in rad. `internals`
    maps the law's named internal quantities (see the law's INTERNAL_FIELDS) to floats.
    """

    X_tau: float
    M_tau: float
    N_tau: float
    prop_speed: float
    stern_plane: float
    rudder: float
    internals: Mapping = MappingProxyType({})   # read-only empty by default
