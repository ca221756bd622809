"""The guidance laws by name: the registry behind the node's and the batch runner's
`law` parameter (config/guidance.yaml).

A law is one module (its gains class and its law class, auv_guidance.law_protocol), one
entry here (or `register` at run time, e.g. a test's own law) and its section in
config/guidance.yaml. The guidance node, the batch runner and the kinematic loop make a
law only through `make_guidance`.
"""

from dataclasses import dataclass

from auv_common.registry import Registry
from auv_guidance.ilos import ClassicILOS, ClassicILOSGains, ImprovedILOS, ImprovedILOSGains
from auv_guidance.projected_ilos import ProjectedILOS, ProjectedILOSGains


@dataclass(frozen=True)
class LawEntry:
    """One registered guidance law: `gains` (a GuidanceGains class: from_parameters),
    `law` (a GuidanceLaw class, made as law(gains)), `section` (the prefix of its
    parameters in config/guidance.yaml, e.g. 'improved' for improved.k3) and `summary`
    (one line for the `law` parameter's description)."""

    gains: type
    law: type
    section: str
    summary: str


REGISTRY = Registry('guidance', {
    'improved_ilos': LawEntry(ImprovedILOSGains, ImprovedILOS, 'improved',
                              'the improved ILOS (8), method 1'),
    'classic_ilos': LawEntry(ClassicILOSGains, ClassicILOS, 'classic',
                             'the classic ILOS (Caharija 2016), method 2'),
    'projected_ilos': LawEntry(ProjectedILOSGains, ProjectedILOS, 'projected',
                               'the projected ILOS (no false equilibrium)'),
})
LAWS = REGISTRY.builtin   # the laws of the package (REGISTRY may gain more at run time)


def register(name, entry):
    """Add the law `entry` (a LawEntry) under `name`; ValueError if the name is taken or
    the entry's law does not name itself `name` (its LAW)."""
    if getattr(entry.law, 'LAW', None) != name:
        raise ValueError(f'guidance law {name!r}: its class {entry.law.__name__} has '
                         f'LAW = {getattr(entry.law, "LAW", None)!r}')
    REGISTRY.register(name, entry)


unregister = REGISTRY.unregister


def law_entry(law, source='guidance parameters'):
    """The LawEntry of `law`; ConfigError (one line, naming the registered laws) else."""
    return REGISTRY.entry(law, source)


def make_guidance(law, params, source='guidance parameters'):
    """The guidance law named `law` (a REGISTRY name) with its gains from the flat
    parameters `params` (u_rd and the law's section; config/guidance.yaml)."""
    entry = law_entry(law, source)
    return entry.law(entry.gains.from_parameters(params, source))
