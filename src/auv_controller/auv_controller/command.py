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


# The mission's end behaviour `stop` (auv_common.mission): propeller stopped, fins neutral.
STOP = Command(X_tau=0.0, M_tau=0.0, N_tau=0.0, prop_speed=0.0, stern_plane=0.0, rudder=0.0)
