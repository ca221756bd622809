"""The path node's parameters to core objects, and their check for a scenario loader.

`values` are a node's flat parameters (dotted names, as config/path.yaml gives them under
``path: ros__parameters``). Errors are ConfigError (or ValueError from VirtualTarget)
naming the key and, for the path, the waypoint (1-based).
"""

import math

from auv_common.params import ConfigError
from auv_path.geometry import path_from_parameters
from auv_path.virtual_target import VirtualTarget


def path_and_target(values):
    """(Path3D, VirtualTarget) from the node's parameters."""
    spacing = values['path.sample_spacing']
    if not (isinstance(spacing, (int, float)) and math.isfinite(spacing) and spacing > 0.0):
        raise ConfigError(f'path.sample_spacing: must be a finite number > 0 m, got {spacing}')
    path = path_from_parameters(values)
    target = VirtualTarget(path, values['target.k1'], values['target.k2'],
                           s0=values['target.s0'], start=values['target.start'])
    return path, target


def check_parameters(values):
    """Raise ConfigError/ValueError if the path node's parameters cannot make a path and
    a target (for auv_bringup.scenario.VALIDATORS, section 'path')."""
    path_and_target(values)
