"""The measured manoeuvring table of an identified vehicle file, read and interpolated.

Pure Python (math, numpy, yaml), no ROS. auv_ident's manoeuvres measure, at each speed
flown, the turn radius, the vertical radius, the steepest climb and dive with a fin at
its limit (auv_ident.measure), and identify writes them into the vehicle file as
comment lines ``# maneuvering.<key>: [...]`` (a scenario loader refuses unknown keys, so
they are not parameters). The path node's feasibility check and fitted path use them at
u_rd where a vehicle file has them (path.maneuvering_table): in a model whose terms all
scale with u^2 the radius cannot change with the speed, a real vehicle's does.

The table lives here, not in auv_ident, because the path node reads it and auv_ident
depends on auv_path (not the other way).
"""

import math
from typing import NamedTuple

import numpy as np
import yaml

KEYS = ('speeds', 'turn_radius', 'vertical_radius', 'climb_deg', 'dive_deg')
PREFIX = '# maneuvering.'


class MeasuredLimits(NamedTuple):
    """What the vehicle did at `speed` (m/s), a fin at its limit: radii in m, climb and
    dive in rad (flight-path elevation)."""

    speed: float
    turn_radius: float
    vertical_radius: float
    climb: float
    dive: float


def measured_limits(figures, speed):
    """MeasuredLimits at `speed` (m/s) interpolated linearly in the table `figures` (the
    `maneuvering.*` lists); ValueError outside its speeds (no extrapolation: a radius
    changes with the speed) or for a table without speeds."""
    speeds = [float(s) for s in figures.get('speeds', [])]
    if not speeds:
        raise ValueError('maneuvering.speeds: the table has no speed')
    if not speeds[0] - 1e-9 <= speed <= speeds[-1] + 1e-9:
        raise ValueError(f'speed {speed:g} m/s is outside the measured speeds '
                         f'[{speeds[0]:g}, {speeds[-1]:g}] m/s')
    value = {key: float(np.interp(speed, speeds, [float(v) for v in figures[key]]))
             for key in KEYS[1:]}
    return MeasuredLimits(float(speed), value['turn_radius'], value['vertical_radius'],
                          math.radians(value['climb_deg']), math.radians(value['dive_deg']))


def read_table(text):
    """The maneuvering.* table of a vehicle file's text ({} if it has none)."""
    found = {}
    for line in text.splitlines():
        if line.startswith(PREFIX):
            key, _, value = line[len(PREFIX):].partition(':')
            found[key.strip()] = yaml.safe_load(value)
    return found
