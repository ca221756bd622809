"""The guidance reference of one instant: what guidance publishes and the autopilot
tracks (the named vector auv_common.interfaces.REFERENCE_FIELDS), as plain numbers."""

import math
from typing import NamedTuple

from auv_common.interfaces import REFERENCE_FIELDS

_RATE_FIELDS = ('u_rd', 'theta_ed', 'psi_ed', 'theta_d', 'psi_d')   # those with a *_dot


class Reference(NamedTuple):
    """The reference of one instant. Angles in rad, rates in rad/s, speed in m/s.

    theta_ed, psi_ed are the desired attitude errors theta_ed^B, psi_ed^B of (8);
    theta_e, psi_e the attitude errors now (section 2); theta_F, psi_F, q_F, r_F the
    attitude and rates of {SF} at the target; theta_d, psi_d the desired absolute pitch
    and yaw (PID baseline). The *_dot fields are time derivatives (the named vector's
    velocity slots). The first 11 fields are REFERENCE_FIELDS in order (a NamedTuple:
    immutable and cheap to build in the control loop).
    """

    u_rd: float
    theta_ed: float
    psi_ed: float
    theta_d: float
    psi_d: float
    theta_e: float
    psi_e: float
    theta_F: float
    psi_F: float
    q_F: float
    r_F: float
    u_rd_dot: float = 0.0
    theta_ed_dot: float = 0.0
    psi_ed_dot: float = 0.0
    theta_d_dot: float = 0.0
    psi_d_dot: float = 0.0

    def values(self):
        """The values in REFERENCE_FIELDS order."""
        return tuple(self[:len(REFERENCE_FIELDS)])

    def rates(self):
        """The derivatives in REFERENCE_FIELDS order (0 where the field has none)."""
        return (self.u_rd_dot, self.theta_ed_dot, self.psi_ed_dot, self.theta_d_dot,
                self.psi_d_dot) + (0.0,) * (len(REFERENCE_FIELDS) - len(_RATE_FIELDS))

    @classmethod
    def from_named(cls, values, rates):
        """From the (values, rates) sequences in REFERENCE_FIELDS order (as
        auv_common.ros_io.read_named_vector returns them). ValueError if not finite."""
        values = [float(x) for x in values]
        rates = [float(x) for x in rates]
        if len(values) != len(REFERENCE_FIELDS) or len(rates) != len(values):
            raise ValueError(f'reference needs {len(REFERENCE_FIELDS)} values and rates '
                             f'({REFERENCE_FIELDS}), got {len(values)} and {len(rates)}')
        if not all(map(math.isfinite, values + rates)):
            raise ValueError('reference has non-finite values')
        return cls(*values, *rates[:len(_RATE_FIELDS)])


if Reference._fields[:len(REFERENCE_FIELDS)] != REFERENCE_FIELDS \
        or REFERENCE_FIELDS[:len(_RATE_FIELDS)] != _RATE_FIELDS:
    raise ImportError('Reference fields out of step with interfaces.REFERENCE_FIELDS')
