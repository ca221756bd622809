"""What the autopilot tracks at one instant: the guidance reference (the named vector
auv_common.interfaces.REFERENCE_FIELDS), as plain numbers."""

from dataclasses import dataclass

import numpy as np

from auv_common.interfaces import REFERENCE_FIELDS


@dataclass(frozen=True)
class Reference:
    """The guidance output of one instant. Angles in rad, rates in rad/s, speed in m/s.

    theta_ed, psi_ed are the desired attitude errors theta_ed^B, psi_ed^B of (8);
    theta_e, psi_e the attitude errors now (section 2); theta_F, psi_F, q_F, r_F the
    attitude and rates of {SF} at the target; theta_d, psi_d the desired absolute pitch
    and yaw (PID baseline). The *_dot fields are time derivatives.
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

    @classmethod
    def from_named(cls, values, rates):
        """From the (values, rates) arrays in REFERENCE_FIELDS order (as
        auv_common.ros_io.read_named_vector returns them). ValueError if not finite."""
        values = np.asarray(values, dtype=float)
        rates = np.asarray(rates, dtype=float)
        if values.shape != (len(REFERENCE_FIELDS),) or rates.shape != values.shape:
            raise ValueError(f'reference needs {len(REFERENCE_FIELDS)} values and rates '
                             f'({REFERENCE_FIELDS}), got {values.shape} and {rates.shape}')
        if not (np.all(np.isfinite(values)) and np.all(np.isfinite(rates))):
            raise ValueError('reference has non-finite values')
        v = dict(zip(REFERENCE_FIELDS, values.tolist()))
        r = dict(zip(REFERENCE_FIELDS, rates.tolist()))
        return cls(**v, u_rd_dot=r['u_rd'], theta_ed_dot=r['theta_ed'],
                   psi_ed_dot=r['psi_ed'], theta_d_dot=r['theta_d'], psi_d_dot=r['psi_d'])

    def to_named(self):
        """(values, rates) lists in REFERENCE_FIELDS order: the inverse of from_named."""
        rates = {'u_rd': self.u_rd_dot, 'theta_ed': self.theta_ed_dot,
                 'psi_ed': self.psi_ed_dot, 'theta_d': self.theta_d_dot,
                 'psi_d': self.psi_d_dot}
        return ([getattr(self, f) for f in REFERENCE_FIELDS],
                [rates.get(f, 0.0) for f in REFERENCE_FIELDS])
