"""The project's configuration error, apart from the modules that raise it (the schema,
the parameter files, the vehicle) so that each imports it without importing the others."""


class ConfigError(ValueError):
    """A parameter file or value is wrong; the message names the file and the key."""
