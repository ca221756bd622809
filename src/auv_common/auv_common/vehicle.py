"""The vehicle's parameter set (REMUS-100, Prestero 2001): one typed record of the
`vehicle.*` parameters of config/remus100.yaml, with the quantities derived from them."""

import dataclasses
import math
from dataclasses import dataclass

from auv_common import propeller
from auv_common.schema import POSITIVE, Schema, Spec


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
        """Build from a mapping of name -> number; unknown or missing entries raise
        ValueError, a value outside its Spec (VEHICLE) ConfigError, naming the key and
        `source`."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - names)
        missing = sorted(names - set(values))
        if unknown:
            raise ValueError(f'{source}: unknown vehicle parameter(s) {unknown}')
        if missing:
            raise ValueError(f'{source}: missing vehicle parameter(s) {missing}')
        return cls(**{key: VEHICLE.check_one(f'vehicle.{key}', values[key], source)
                      for key in names})

    def check(self, source='vehicle'):
        """Each coefficient against its Spec (VEHICLE): ConfigError naming it."""
        for field in dataclasses.fields(self):
            VEHICLE.check_one(f'vehicle.{field.name}', getattr(self, field.name), source)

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


# What each vehicle.* parameter is, generated from these tables (Prestero's names and
# SI units): a name's own words, else its group's by prefix; the bound where the physics
# needs one (a size, a mass, a density, an inertia, a limit: > 0).
WORDS = {'length': ('overall length', 'm'), 'diameter': ('hull diameter', 'm'),
         'rho': ('water density', 'kg/m^3'), 'g': ('gravity', 'm/s^2'),
         'weight': ('weight W', 'N'), 'buoyancy': ('buoyancy B', 'N'),
         'x_fin': ('fins\' position along x from the CB', 'm'),
         'prop_diameter': ('propeller diameter', 'm'),
         'prop_nominal_rpm': ('propeller rpm of the nominal thrust and torque', 'rpm'),
         'prop_thrust_nominal': ('propeller thrust at prop_nominal_rpm', 'N'),
         'prop_torque_nominal': ('propeller torque at prop_nominal_rpm', 'N m'),
         'fin_angle_max_deg': ('fin deflection limit', 'deg'),
         'fin_rate_max_deg_s': ('fin rate limit', 'deg/s'),
         'prop_rpm_max': ('propeller speed limit', 'rpm'),
         'prop_rpm_rate_max': ('propeller acceleration limit', 'rpm/s')}
GROUPS = (('_g', 'centre of gravity {}, from the CB', 'm'),
          ('_b', 'centre of buoyancy {}, from the CB', 'm'),
          ('I_', 'moment of inertia {}', 'kg m^2'),
          ('dot', 'added mass {} (Prestero 2001)', 'SI'),
          ('', 'hydrodynamic coefficient {} (Prestero 2001)', 'SI'))
POSITIVE_NAMES = ('length', 'diameter', 'rho', 'g', 'weight', 'buoyancy', 'I_xx', 'I_yy',
                  'I_zz', 'prop_diameter', 'prop_nominal_rpm', 'prop_thrust_nominal',
                  'fin_rate_max_deg_s', 'prop_rpm_max', 'prop_rpm_rate_max')


def vehicle_spec(name):
    """The Spec of vehicle.<name> (the tables above)."""
    if name in WORDS:
        words, unit = WORDS[name]
    else:
        words, unit = next((w.format(name), u) for key, w, u in GROUPS
                           if key in name or not key)
    if name == 'fin_angle_max_deg':
        return Spec(words, unit, low=0.0, high=90.0, low_open=True, high_open=True)
    return Spec(words, unit, **(POSITIVE if name in POSITIVE_NAMES else {}))


# The vehicle.* parameters of every node that reads the vehicle.
VEHICLE = Schema({f'vehicle.{f.name}': vehicle_spec(f.name)
                  for f in dataclasses.fields(VehicleParams)})


# Hydrodynamic coefficients: the ones that the model-uncertainty multiplier scales
# (added mass, cross terms, drag, lift, fin lift). Mass, inertia, geometry and the
# propeller are not hydrodynamic coefficients and stay nominal.
HYDRODYNAMIC_COEFFICIENTS = tuple(
    f.name for f in dataclasses.fields(VehicleParams)
    if f.name[:2] in ('X_', 'Y_', 'Z_', 'K_', 'M_', 'N_'))
