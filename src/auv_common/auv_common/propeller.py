"""The REMUS-100 propeller law, written once for the plant, the autopilot's actuator
mapping and thrust map, the feasibility check, the identification and the metrics.
Pure functions of floats (or numpy arrays), no ROS.

docs/vehicle.md "Propeller": the quadratic law of thrust T and roll torque Q against the
shaft speed n in rev/s,

    T = K_T rho n|n| D_p^4,        Q = K_Q rho n|n| D_p^5,

with K_T and K_Q chosen so that the law gives the thesis's figures at prop_nominal_rpm
(3.86 N and -0.543 N m at 1500 rpm: K_T ~ 0.0157, a net figure). docs/method.md §5 takes
its inverse, n = sqrt(X_tau / (K_T rho D_p^4)). The shaft speed is published in rad/s
(omega = 2 pi n) and configured in rpm.
"""

import math

from auv_common.angles import TWO_PI      # rad per revolution


def rpm_to_rad_s(rpm):
    """Shaft speed rpm -> rad/s."""
    return rpm * TWO_PI / 60.0


def rad_s_to_rpm(speed):
    """Shaft speed rad/s -> rpm."""
    return speed * 60.0 / TWO_PI


def rad_s_to_rev_s(speed):
    """Shaft speed rad/s -> rev/s, the n of the law."""
    return speed / TWO_PI


def rev_s_to_rad_s(n):
    """Shaft speed rev/s -> rad/s."""
    return TWO_PI * n


def signed_square(n):
    """n|n|: the law's dependence on the speed (negative speed, reverse thrust)."""
    return n * abs(n)


def coefficient_from(figure, rpm, rho, diameter, power):
    """K of figure = K rho n|n| D^power at `rpm` (> 0): K_T from the nominal thrust
    (power 4), K_Q from the nominal torque (power 5, signed as the torque)."""
    n = rpm / 60.0
    return figure / (rho * n * n * diameter ** power)


def thrust_gain(vehicle):
    """K_T rho D_p^4, N/(rev/s)^2: T = thrust_gain n|n|."""
    return vehicle.K_T * vehicle.rho * vehicle.prop_diameter ** 4


def gains_rad_s(vehicle):
    """(thrust, torque) per omega|omega| with omega in rad/s: the law as the plant and the
    identification apply it to a shaft speed in rad/s."""
    return (vehicle.K_T * vehicle.rho * vehicle.prop_diameter ** 4 / TWO_PI ** 2,
            vehicle.K_Q * vehicle.rho * vehicle.prop_diameter ** 5 / TWO_PI ** 2)


def thrust(vehicle, speed):
    """T (N) at the shaft speed `speed` rad/s."""
    return thrust_gain(vehicle) * signed_square(rad_s_to_rev_s(speed))


def max_thrust(vehicle):
    """T at prop_rpm_max, N: the most the propeller gives."""
    return thrust(vehicle, vehicle.prop_speed_max)


def speed_for(gain, X):
    """The shaft speed (rad/s) of thrust X (N) by T = gain n|n| (docs/method.md §5's
    inverse; negative X: reverse)."""
    return rev_s_to_rad_s(math.copysign(math.sqrt(abs(X) / gain), X))
