"""The guidance laws by name: the node's and the batch runner's `law` parameter
(config/guidance.yaml)."""

from auv_common.params import ConfigError
from auv_guidance.ilos import ClassicILOS, ClassicILOSGains, ImprovedILOS, ImprovedILOSGains
from auv_guidance.projected_ilos import ProjectedILOS, ProjectedILOSGains

LAWS = ('improved_ilos', 'classic_ilos', 'projected_ilos')


def make_guidance(law, params, source='guidance parameters'):
    """The guidance law named `law` (one of LAWS) with its gains from the flat parameters
    `params` (u_rd and the law's section improved.*, classic.* or projected.*;
    config/guidance.yaml)."""
    if law == 'improved_ilos':
        return ImprovedILOS(ImprovedILOSGains.from_parameters(params, source))
    if law == 'classic_ilos':
        return ClassicILOS(ClassicILOSGains.from_parameters(params, source))
    if law == 'projected_ilos':
        return ProjectedILOS(ProjectedILOSGains.from_parameters(params, source))
    raise ConfigError(f'{source}: law must be one of {LAWS}, got {law!r}')
