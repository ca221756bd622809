"""What a node's parameters are, written once: a `Spec` per parameter (its description,
unit, bound, choices and why it is read-only), gathered in a `Schema` {dotted name: Spec}.

From a Schema come the node's declarations (`descriptions`, `read_only`, `descriptor`:
the rcl_interfaces ParameterDescriptor with its FloatingPointRange / IntegerRange, so
``ros2 param describe`` shows the bound), the start-up check (`check`), the gains of a
law (`build`) and the docs' tables (auv_bringup.docs_tables, from each Spec's
description, unit and bound). The defaults are not here: they are in config/ only
(auv_common.params.node_defaults).

A gains dataclass carries its Specs in its fields' metadata (`param`), and
``Schema.of(Gains, 'section.')`` is the schema of its section; a node's other parameters
are a table ``Schema({name: Spec(...)})``. Schemas merge with ``|`` (the same name
twice must be the same Spec).

`number` is the project's one number check: a bool is not a number (``True`` is refused,
not read as 1.0), nor is a string or None; NaN and +-inf are refused unless allowed; an
integer is taken for a float.
"""

import dataclasses
import math
from collections.abc import Mapping

from auv_common.errors import ConfigError

# kinds of parameter value (FLOATS: a list of numbers, each within the bound)
FLOAT, INT, STR, BOOL, ANY, FLOATS = 'float', 'int', 'str', 'bool', 'any', 'floats'
INT64 = (-2 ** 63, 2 ** 63 - 1)
# the bound of a value that must be > 0: param(..., **POSITIVE)
POSITIVE = {'low': 0.0, 'low_open': True}


def bound_text(low=None, high=None, low_open=False, high_open=False):
    """'> 0', '>= 0', '<= 1', 'in (0, 1]' ...; '' when unbounded."""
    if low is not None and high is not None:
        return f'in {"(" if low_open else "["}{low:g}, {high:g}{")" if high_open else "]"}'
    if low is not None:
        return f'{">" if low_open else ">="} {low:g}'
    if high is not None:
        return f'{"<" if high_open else "<="} {high:g}'
    return ''


def number(value, where, low=None, high=None, low_open=False, high_open=False,
           finite=True, integer=False):
    """`value` as a float (an int when `integer`) or ConfigError '<where> must be ...'.

    A bool is refused (``True`` is not 1.0), so are strings, None and, unless
    `finite` is False, NaN and +-inf; an integer is taken for a float (not a float for an
    integer). `low`/`high` bound it, open (strict) at an end whose `*_open` is True.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f'{where} must be {"an integer" if integer else "a number"}, '
                          f'got {value!r}')
    if integer and not isinstance(value, int):
        raise ConfigError(f'{where} must be an integer, got {value!r}')
    value = int(value) if integer else float(value)
    if finite and not math.isfinite(value):
        raise ConfigError(f'{where} must be finite, got {value}')
    if math.isnan(value):
        raise ConfigError(f'{where} must be a number, got {value}')
    below = low is not None and (value <= low if low_open else value < low)
    above = high is not None and (value >= high if high_open else value > high)
    if below or above:
        raise ConfigError(f'{where} must be {bound_text(low, high, low_open, high_open)}, '
                          f'got {value}')
    return value


@dataclasses.dataclass(frozen=True)
class Spec:
    """One parameter: what it is (`description`, `unit`), what it may be (`kind`, a
    bound `low`/`high` open or closed at each end, or `choices`; a FLOATS list its
    `size` when fixed, the bound holding for each element), and, when it cannot
    change while the node runs, why (`read_only`). `key`: the full parameter name of a
    gains field that is not under its section's prefix (u_rd)."""

    description: str
    unit: str = ''
    kind: str = FLOAT
    low: float = None
    high: float = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple = ()
    read_only: str = None
    finite: bool = True
    key: str = None
    size: int = None

    def bound(self):
        """The bound in words ('> 0', 'in [0, 1]', 'one of ...', '3 numbers, each >= 0'),
        '' when there is none."""
        if self.choices:
            return 'one of ' + ', '.join(str(c) for c in self.choices)
        bound = bound_text(self.low, self.high, self.low_open, self.high_open)
        if self.kind != FLOATS:
            return bound
        words = [f'{self.size} numbers'] if self.size is not None else []
        return ', '.join(words + ([f'each {bound}'] if bound else []))

    def text(self):
        """The description with its unit and bound: the declared description."""
        text = self.description + (f', {self.unit}' if self.unit else '')
        bound = self.bound()
        return text + (f' ({bound})' if bound and not self.choices else '')

    def check(self, value, where):
        """The value checked against the kind and the bound (ConfigError naming `where`)."""
        if self.kind in (FLOAT, INT):
            value = number(value, where, self.low, self.high, self.low_open,
                           self.high_open, self.finite, self.kind == INT)
        elif self.kind == FLOATS:
            value = self._numbers(value, where)
        elif self.kind == BOOL and not isinstance(value, bool):
            raise ConfigError(f'{where} must be true or false, got {value!r}')
        elif self.kind == STR and not isinstance(value, str):
            raise ConfigError(f'{where} must be a string, got {value!r}')
        if self.choices and value not in self.choices:
            raise ConfigError(f'{where} must be one of {tuple(self.choices)}, got {value!r}')
        return value

    def _numbers(self, value, where):
        """A FLOATS value as a tuple of floats, or ConfigError naming `where` (the size)
        or `where[i]` (an element)."""
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f'{where} must be a list of numbers, got {value!r}')
        if self.size is not None and len(value) != self.size:
            raise ConfigError(f'{where} must be {self.size} finite numbers, got '
                              f'{list(value)}')
        return tuple(number(v, f'{where}[{i}]', self.low, self.high, self.low_open,
                            self.high_open, self.finite) for i, v in enumerate(value))

    def descriptor_fields(self):
        """{'floating_point_range' | 'integer_range': [range]} for a bounded number (an
        open end is closed in the descriptor: the schema's check refuses the end itself),
        else {}."""
        if self.kind not in (FLOAT, INT) or (self.low is None and self.high is None):
            return {}
        from rcl_interfaces.msg import (  # noqa: PLC0415 (ROS only for a node: the core stays ROS-free)
            FloatingPointRange, IntegerRange)
        if self.kind == INT:
            low = INT64[0] if self.low is None else int(math.ceil(self.low))
            high = INT64[1] if self.high is None else int(math.floor(self.high))
            return {'integer_range': [IntegerRange(from_value=low, to_value=high, step=0)]}
        low = -math.inf if self.low is None else float(self.low)
        high = math.inf if self.high is None else float(self.high)
        return {'floating_point_range': [FloatingPointRange(from_value=low, to_value=high,
                                                            step=0.0)]}


def param(description, unit='', default=dataclasses.MISSING, **bounds):
    """A dataclass field whose metadata carries its Spec(description, unit, **bounds).
    No default: the parameter's default is in config/; `default` only for a field a
    law's own constructors may leave out (the paper's value of a switch, 0 = off)."""
    return dataclasses.field(default=default,
                             metadata={'spec': Spec(description, unit, **bounds)})


def specified(spec):
    """A dataclass field (no default) whose metadata carries the Spec `spec`, written
    once elsewhere (the table of the module that owns the parameter)."""
    return dataclasses.field(metadata={'spec': spec})


def nested(gains):
    """A dataclass field holding the gains dataclass `gains`, whose parameters are under
    '<prefix><field name>.' (PID's pid.surge.kp)."""
    return dataclasses.field(metadata={'nested': gains})


def check_fields(gains, prefix=''):
    """Check every field of the gains instance `gains` that has a Spec against it
    (ConfigError '<prefix><field> must be ...'), an int stored as the float: what a
    gains dataclass's __post_init__ calls, so a direct construction is checked too."""
    for f, spec in _fields(type(gains)):
        value = spec.check(getattr(gains, f.name), f'{spec.key or prefix + f.name}')
        object.__setattr__(gains, f.name, value)


def described(text):
    """A Spec of a parameter that only has a description (kind ANY: the node checks it)."""
    return Spec(text, kind=ANY)


class Schema(Mapping):
    """{dotted parameter name: Spec}, in declaration order."""

    def __init__(self, entries=()):
        self._specs = {}
        for name, spec in dict(entries).items():
            self._specs[name] = spec if isinstance(spec, Spec) else described(spec)

    @classmethod
    def of(cls, gains, prefix=''):
        """The schema of a gains dataclass: each field `f` with a Spec is `prefix + f`
        (or the Spec's `key`); a `nested` field's gains are under `prefix + f + '.'`."""
        schema = cls()
        for f in dataclasses.fields(gains):
            if 'spec' in f.metadata:
                schema = schema | {f.metadata['spec'].key or prefix + f.name: f.metadata['spec']}
            elif 'nested' in f.metadata:
                schema = schema | cls.of(f.metadata['nested'], f'{prefix}{f.name}.')
        return schema

    @classmethod
    def of_laws(cls, registry):
        """The parameters of every law of a registry ({name: entry}, each entry with its
        gains class `gains` and its section `section`): one schema per gains class."""
        schema = cls()
        for entry in registry.values():
            schema = schema | cls.of(entry.gains, f'{entry.section}.')
        return schema

    def __getitem__(self, name):
        return self._specs[name]

    def __iter__(self):
        return iter(self._specs)

    def __len__(self):
        return len(self._specs)

    def __or__(self, other):
        merged = dict(self._specs)
        for name, spec in Schema(other).items():
            merged[name] = _merged(name, merged[name], spec) if name in merged else spec
        return Schema(merged)

    def __ror__(self, other):
        return Schema(other) | self

    def spec(self, name):
        """The Spec of `name` or None."""
        return self._specs.get(name)

    def descriptions(self):
        """{name: description with unit and bound}."""
        return {name: spec.text() for name, spec in self._specs.items()}

    def read_only(self):
        """{name: why} of the parameters that cannot change while the node runs."""
        return {name: spec.read_only for name, spec in self._specs.items()
                if spec.read_only}

    def descriptor(self, name, why=None):
        """The rcl_interfaces ParameterDescriptor of `name`: the description, '[dynamic]' or
        '[read-only: why]', and the range of a bounded number."""
        from rcl_interfaces.msg import (  # noqa: PLC0415 (ROS only for a node: the core stays ROS-free)
            ParameterDescriptor)
        spec = self._specs[name]
        why = why if why is not None else spec.read_only
        return ParameterDescriptor(
            description=spec.text() + (f' [read-only: {why}]' if why else ' [dynamic]'),
            read_only=why is not None, **spec.descriptor_fields())

    def check(self, values, source=''):
        """{name: checked value} of the names of the schema present in `values`
        (ConfigError '<source>: <name> must be ...' for the first bad one; without a
        source '<name> must be ...', for a caller that names the source itself)."""
        return {name: spec.check(values[name], f'{source}: {name}' if source else name)
                for name, spec in self._specs.items() if name in values}

    def check_one(self, name, value, source):
        """The value of one parameter checked (unchanged when the schema does not know it)."""
        spec = self._specs.get(name)
        return value if spec is None else spec.check(value, f'{source}: {name}')


_CHECKS = ('kind', 'low', 'high', 'low_open', 'high_open', 'choices', 'finite')


def _merged(name, first, later):
    """One Spec of a name two schemas give: the checks of the typed one (two typed ones
    must check alike, else ValueError), the later one's words (a node's own description
    of a shared parameter wins, as a later dict entry did)."""
    typed = [spec for spec in (first, later) if spec.kind != ANY]
    if len(typed) == 2 and any(getattr(first, c) != getattr(later, c) for c in _CHECKS):
        raise ValueError(f'parameter {name} has two different specs')
    checks = typed[-1] if typed else later
    return dataclasses.replace(checks, description=later.description, unit=later.unit,
                               read_only=later.read_only or first.read_only)


def _fields(gains):
    return [(f, f.metadata['spec']) for f in dataclasses.fields(gains) if 'spec' in f.metadata]


def build(gains, prefix, params, source):
    """An instance of the gains dataclass `gains` from the flat parameters `params`
    (its schema, `Schema.of(gains, prefix)`): ConfigError names a missing or bad key."""
    values = {}
    for f in dataclasses.fields(gains):
        if 'nested' in f.metadata:
            values[f.name] = build(f.metadata['nested'], f'{prefix}{f.name}.', params, source)
            continue
        if 'spec' not in f.metadata:
            continue
        spec = f.metadata['spec']
        key = spec.key or prefix + f.name
        if key not in params:
            raise ConfigError(f'{source}: missing {key}')
        values[f.name] = spec.check(params[key], f'{source}: {key}')
    return gains(**values)
