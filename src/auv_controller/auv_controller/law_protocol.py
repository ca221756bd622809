"""What an autopilot law provides (no ROS): the interface the autopilot node and the
batch runner rely on, and every law of the registry (auv_controller.autopilot.REGISTRY)
has (a test checks each registered one).

A law is made as `Law(gains, vehicle, mapping)`: its gains (from the flat parameters by
the registry entry's `gains_from(params, source)`, ConfigError naming a bad key), the
NOMINAL VehicleParams and an auv_controller.actuators.ActuatorMapping.
"""

from typing import Any, Protocol, runtime_checkable


@runtime_checkable
class AutopilotLaw(Protocol):
    """One autopilot law: `step(reference, eta, nu_r, dt) -> Command`.

    INTERNAL_FIELDS: the keys of Command.internals (published on autopilot/internals);
    gains, mapping: its gains and ActuatorMapping; retune(gains, mapping): new ones from
    the next step, states kept; step: the command of this instant for the
    auv_common.reference.Reference, eta = [x y z phi theta psi] (NED, rad) and
    nu_r = [u_r v_r w_r p q r] (m/s, rad/s), dt s after the previous one (0 on the first)."""

    INTERNAL_FIELDS: tuple
    gains: Any
    mapping: Any

    def retune(self, gains, mapping) -> None: ...

    def step(self, reference, eta, nu_r, dt): ...
