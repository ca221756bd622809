"""The vehicle's parameter set (REMUS-100, Prestero 2001): one typed record of the
`vehicle.*` parameters of config/remus100.yaml, with the quantities derived from them."""

import dataclasses
import math
from dataclasses import dataclass

from auv_common import propeller


@dataclass(frozen=True)
class VehicleParams:
    """Every coefficient of config/remus100.yaml; SI units, body axes at the CB.

    Names follow Prestero: X_uu is X_u|u|, Y_uudr is Y_uu delta_r, X_udot is X_u-dot.
    """

    length: float
    diameter: float
    rho: float
    g: float
    weight: float
    buoyancy: float
    x_g: float
    y_g: float
    z_g: float
    x_b: float
    y_b: float
    z_b: float
    I_xx: float
    I_yy: float
    I_zz: float
    X_udot: float
    Y_vdot: float
    Y_rdot: float
    Z_wdot: float
    Z_qdot: float
    K_pdot: float
    M_wdot: float
    M_qdot: float
    N_vdot: float
    N_rdot: float
    X_wq: float
    X_qq: float
    X_vr: float
    X_rr: float
    Y_ura: float
    Y_wp: float
    Y_pq: float
    Z_uqa: float
    Z_vp: float
    Z_rp: float
    M_uqa: float
    M_uwa: float
    M_vp: float
    M_rp: float
    N_uva: float
    N_ura: float
    N_wp: float
    N_pq: float
    X_uu: float
    Y_vv: float
    Y_rr: float
    Z_ww: float
    Z_qq: float
    M_ww: float
    M_qq: float
    N_vv: float
    N_rr: float
    K_pp: float
    Y_uv: float
    Z_uw: float
    Y_ur: float
    Z_uq: float
    M_uw: float
    M_uq: float
    N_uv: float
    N_ur: float
    Y_uudr: float
    Z_uuds: float
    M_uuds: float
    N_uudr: float
    x_fin: float
    prop_diameter: float
    prop_nominal_rpm: float
    prop_thrust_nominal: float
    prop_torque_nominal: float
    fin_angle_max_deg: float
    fin_rate_max_deg_s: float
    prop_rpm_max: float
    prop_rpm_rate_max: float

    @classmethod
    def from_dict(cls, values, source='vehicle parameters'):
        """Build from a mapping of name -> number; unknown, missing or non-finite
        entries raise ValueError naming the key and `source`."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - names)
        missing = sorted(names - set(values))
        if unknown:
            raise ValueError(f'{source}: unknown vehicle parameter(s) {unknown}')
        if missing:
            raise ValueError(f'{source}: missing vehicle parameter(s) {missing}')
        clean = {}
        for key in names:
            value = values[key]
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f'{source}: vehicle.{key} must be a number, got {value!r}')
            if not math.isfinite(value):
                raise ValueError(f'{source}: vehicle.{key} must be finite, got {value!r}')
            clean[key] = float(value)
        params = cls(**clean)
        params.check()
        return params

    def check(self):
        """Physical sanity: positive mass, inertia, size, density and limits."""
        for key in ('length', 'diameter', 'rho', 'g', 'weight', 'buoyancy', 'I_xx', 'I_yy',
                    'I_zz', 'prop_diameter', 'prop_nominal_rpm', 'prop_thrust_nominal',
                    'fin_angle_max_deg', 'fin_rate_max_deg_s', 'prop_rpm_max',
                    'prop_rpm_rate_max'):
            if getattr(self, key) <= 0.0:
                raise ValueError(f'vehicle.{key} must be > 0, got {getattr(self, key)}')
        if self.fin_angle_max_deg >= 90.0:
            raise ValueError(f'vehicle.fin_angle_max_deg must be < 90, '
                             f'got {self.fin_angle_max_deg}')

    def replace(self, **changes):
        """A copy with some coefficients changed."""
        return dataclasses.replace(self, **changes)

    # --- Derived quantities ---
    @property
    def mass(self):
        """m = W / g, kg."""
        return self.weight / self.g

    @property
    def K_T(self):
        """Thrust coefficient of T = K_T rho n|n| D^4 (n rev/s), from the nominal thrust
        (auv_common.propeller)."""
        return propeller.coefficient_from(self.prop_thrust_nominal, self.prop_nominal_rpm,
                                          self.rho, self.prop_diameter, 4)

    @property
    def K_Q(self):
        """Torque coefficient of Q = K_Q rho n|n| D^5 (n rev/s), signed as K_prop."""
        return propeller.coefficient_from(self.prop_torque_nominal, self.prop_nominal_rpm,
                                          self.rho, self.prop_diameter, 5)

    @property
    def fin_angle_max(self):
        """Fin angle limit, rad."""
        return math.radians(self.fin_angle_max_deg)

    @property
    def fin_rate_max(self):
        """Fin rate limit, rad/s."""
        return math.radians(self.fin_rate_max_deg_s)

    @property
    def prop_speed_max(self):
        """Propeller speed limit, rad/s."""
        return propeller.rpm_to_rad_s(self.prop_rpm_max)

    @property
    def prop_accel_max(self):
        """Propeller acceleration limit, rad/s^2."""
        return propeller.rpm_to_rad_s(self.prop_rpm_rate_max)


# Hydrodynamic coefficients: the ones that the model-uncertainty multiplier scales
# (added mass, cross terms, drag, lift, fin lift). Mass, inertia, geometry and the
# propeller are not hydrodynamic coefficients and stay nominal.
HYDRODYNAMIC_COEFFICIENTS = tuple(
    f.name for f in dataclasses.fields(VehicleParams)
    if f.name[:2] in ('X_', 'Y_', 'Z_', 'K_', 'M_', 'N_'))
