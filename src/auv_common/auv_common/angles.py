"""Angle helpers shared by every package (radians throughout)."""

import math

import numpy as np


def wrap_to_pi(angle):
    """Wrap an angle (scalar or array, rad) to [-pi, pi)."""
    wrapped = np.mod(np.asarray(angle, dtype=float) + math.pi, 2.0 * math.pi) - math.pi
    return float(wrapped) if np.ndim(wrapped) == 0 else wrapped
