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

    LAW: the name it is registered under (auv_controller.autopilot.REGISTRY; a law
    registered again under another name keeps its class's); INTERNAL_FIELDS: the keys of
    Command.internals (published on autopilot/internals); gains, mapping: its gains and
    ActuatorMapping; retune(gains, mapping): new ones from the next step, states kept;
    step: the command of this instant for the auv_common.reference.Reference,
    eta = [x y z phi theta psi] (NED, rad) and nu_r = [u_r v_r w_r p q r] (m/s, rad/s),
    dt s after the previous one (0 on the first).

    A law may do its maths in a pure kernel function (auv_controller.kernel_law: the
    built-in laws are KernelLaws, whose KERNEL a compiled loop can run); one without
    does it in `step`."""

    LAW: str
    INTERNAL_FIELDS: tuple
    gains: Any
    mapping: Any

    def retune(self, gains, mapping) -> None: ...

    def step(self, reference, eta, nu_r, dt): ...
