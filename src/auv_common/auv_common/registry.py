"""A registry of laws by name (no ROS): the table a package's laws are chosen from by a
node's `law` parameter, open to laws registered at run time (e.g. a test's own).
auv_guidance.laws and auv_controller.autopilot each hold one."""

from auv_common.params import ConfigError


class Registry(dict):
    """{name: entry} of the `kind` of laws ('guidance', 'autopilot'); the entries given
    at construction are the package's own (`builtin`: they cannot be removed)."""

    def __init__(self, kind, entries):
        super().__init__(entries)
        self.kind = kind
        self.builtin = tuple(entries)

    def register(self, name, entry):
        """Add `entry` under `name`; ValueError if the name is taken."""
        if name in self:
            raise ValueError(f'{self.kind} law {name!r} is registered already')
        self[name] = entry

    def unregister(self, name):
        """Remove the law `name` added by `register`; ValueError for a package's own."""
        if name in self.builtin:
            raise ValueError(f"{self.kind} law {name!r} is one of the package's, not "
                             'removable')
        self.pop(name, None)

    def entry(self, name, source):
        """The entry of `name`; ConfigError (one line, naming the registered laws) else."""
        if name not in self:
            raise ConfigError(f'{source}: law must be one of the registered {self.kind} laws '
                              f'{", ".join(self)}; got {name!r}')
        return self[name]
