"""What a guidance law provides (no ROS): the interface the guidance node, the batch
runner and the kinematic loop rely on, and every law of the registry
(auv_guidance.laws.REGISTRY) has (a test checks each registered one).

A law is made from its gains, `Law(gains)`, the gains from the flat parameters by
`Gains.from_parameters(params, source)` (u_rd and the law's section of
config/guidance.yaml; ConfigError naming a missing or bad key).
"""

from typing import Any, Protocol, runtime_checkable


@runtime_checkable
class GuidanceGains(Protocol):
    """A law's gains: a frozen dataclass with the desired relative surge speed u_rd (m/s;
    the loiter retune replaces it, auv_guidance.ilos.with_speed)."""

    u_rd: float

    @classmethod
    def from_parameters(cls, params, source='guidance parameters'): ...


@runtime_checkable
class GuidanceLaw(Protocol):
    """One guidance law: `step(errors, frame, dt) -> GuidanceOutput`.

    LAW: its registered name; INTERNAL_FIELDS: the names of GuidanceOutput.internals (and
    of their rates, internal_rates), published on guidance/internals; gains: its
    GuidanceGains; look_ahead: (Delta_h, Delta_v), m, of the LOS point
    (auv_guidance.ilos.los_point); retune(gains): new gains from the next step, states kept;
    step: advance the states by dt (s, >= 0; 0 on the first instant) with the previous
    instant's rates, then the output at this instant of the TrackingErrors and PathFrame
    (auv_guidance.ilos).

    A law may do its per-instant maths in a pure kernel function of floats that `step`
    calls (ilos.improved_ilos_step, ilos.classic_ilos_step,
    projected_ilos.projected_ilos_step: a compiled loop can run the same source); one
    without does it in `step`."""

    LAW: str
    INTERNAL_FIELDS: tuple
    gains: Any

    @property
    def look_ahead(self) -> tuple: ...

    def retune(self, gains) -> None: ...

    def step(self, errors, frame, dt): ...
