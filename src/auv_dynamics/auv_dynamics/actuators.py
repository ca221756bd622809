"""The REMUS-100's actuators as the plant moves them: the command saturated to the angle
and speed limits, and the slew of a rate- and angle-limited actuator (fins, propeller
speed). The propeller's thrust and torque are auv_common.propeller's. Plain floats, no
ROS."""

import math


def clamp(value, limit):
    """value limited to [-limit, limit]."""
    return -limit if value < -limit else (limit if value > limit else value)


def slew(start, target, rate_max, elapsed):
    """The position of an actuator that moves from `start` towards `target` at most at
    `rate_max` (units/s) after `elapsed` seconds (exact: it stops on the target)."""
    step = rate_max * elapsed
    diff = target - start
    if diff > step:
        return start + step
    if diff < -step:
        return start - step
    return target


# Relative margin above a limit within which a command still counts as in range.
RANGE_TOLERANCE = 1e-9


class ActuatorLimits:
    """Angle, rate and speed limits of the actuators (from VehicleParams, SI units)."""

    def __init__(self, vehicle):
        self.fin_angle_max = vehicle.fin_angle_max      # rad
        self.fin_rate_max = vehicle.fin_rate_max        # rad/s
        self.prop_speed_max = vehicle.prop_speed_max    # rad/s
        self.prop_accel_max = vehicle.prop_accel_max    # rad/s^2

    def clip_command(self, prop_speed, stern_plane, rudder):
        """The command saturated to the speed and angle limits (rad/s, rad, rad).

        Raises ValueError for a command that is not finite.
        """
        for name, value in (('propeller', prop_speed), ('stern_plane', stern_plane),
                            ('rudder', rudder)):
            if not math.isfinite(value):
                raise ValueError(f'actuator command {name} is not finite: {value!r}')
        return (clamp(prop_speed, self.prop_speed_max), clamp(stern_plane, self.fin_angle_max),
                clamp(rudder, self.fin_angle_max))

    def out_of_range(self, prop_speed, stern_plane, rudder):
        """Why a command (rad/s, rad, rad) is not one these actuators can take: a value
        that is not finite or beyond its limit (`RANGE_TOLERANCE` relative: a command
        saturated at the limit by a controller that computes the limit the same way is
        in range); '' for a command in range."""
        for name, value, limit, unit in (('propeller', prop_speed, self.prop_speed_max, 'rad/s'),
                                         ('stern_plane', stern_plane, self.fin_angle_max, 'rad'),
                                         ('rudder', rudder, self.fin_angle_max, 'rad')):
            if not math.isfinite(value):
                return f'{name} is not finite ({value!r})'
            if abs(value) > limit * (1.0 + RANGE_TOLERANCE):
                return f'{name} {value:.6g} {unit} is beyond the limit +-{limit:.6g} {unit}'
        return ''

    def at(self, start, target, elapsed):
        """Actuator positions (prop speed, stern plane, rudder) `elapsed` s after `start`
        when commanded to the (already clipped) `target`."""
        return (slew(start[0], target[0], self.prop_accel_max, elapsed),
                slew(start[1], target[1], self.fin_rate_max, elapsed),
                slew(start[2], target[2], self.fin_rate_max, elapsed))
