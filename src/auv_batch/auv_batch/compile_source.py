"""numba.njit applied to the project's own functions as their source is (no ROS, no second
copy of the maths): `compiled(f)` compiles f and every plain Python function f names
(a global, or an attribute of a module it names, e.g. `propeller.speed_for`), the same
way, once per function; `method_function` makes a method's code a function of a named
tuple of the attributes it reads.

The compiled functions are cached (numba cache=True, in the __pycache__ of the source's
package). numba invalidates a cached function when ITS file changes, not when a function
it calls does; so each compiled function's name carries a fingerprint of its code, of
the constants it reads and of everything it calls, recursively: a change anywhere below
a function compiles it anew (an old entry is never taken for it). For the same reason a
numba dispatcher met on the way (a function someone decorated with numba.njit) is
compiled anew from its Python function rather than called with its own cache.
"""

import hashlib
import math
import types

import numba
import numpy as np

_COMPILED = {}
_FINGERPRINTS = {}
_UNCHANGED_MODULES = (math, np, numba)
_CONSTANTS = (bool, int, float, str, tuple, type(None))


def names_of(code):
    """The global and attribute names a code object (and the code it holds) uses."""
    names = set(code.co_names)
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            names |= names_of(const)
    return names


def _code_bytes(code):
    """The bytes that define a code object (its nested code included), stable across
    processes (a frozenset's members sorted: string hashing is salted per process)."""
    parts = [code.co_code, repr(code.co_names).encode(), repr(code.co_varnames).encode()]
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            parts.append(_code_bytes(const))
        elif isinstance(const, frozenset):
            parts.append(repr(sorted(map(repr, const))).encode())
        else:
            parts.append(repr(const).encode())
    return b'\0'.join(parts)


def _referenced(function):
    """(name, value) of the globals and module attributes `function` reads, sorted."""
    names = names_of(function.__code__)
    found = []
    for name in sorted(names):
        if name not in function.__globals__:
            continue
        value = function.__globals__[name]
        found.append((name, value))
        if isinstance(value, types.ModuleType) and value not in _UNCHANGED_MODULES:
            found.extend((f'{name}.{attr}', getattr(value, attr)) for attr in sorted(names)
                         if hasattr(value, attr))
    return found


def fingerprint(function, stack=()):
    """sha256 (hex) of `function`'s code, of the constants, arrays and named tuples'
    fields it reads and of the fingerprints of the functions it calls (numba
    dispatchers: their Python function)."""
    if isinstance(function, numba.core.registry.CPUDispatcher):
        function = function.py_func
    if function in _FINGERPRINTS:
        return _FINGERPRINTS[function]
    digest = hashlib.sha256(_code_bytes(function.__code__))
    digest.update(_SCHEME)   # how this module compiles: a change here compiles anew
    for name, value in _referenced(function):
        if isinstance(value, numba.core.registry.CPUDispatcher):
            value = value.py_func
        if isinstance(value, types.FunctionType):
            if value not in stack and value is not function:
                digest.update(f'{name}:{fingerprint(value, stack + (function,))}'.encode())
        elif isinstance(value, _CONSTANTS):
            digest.update(f'{name}={value!r}'.encode())
        elif isinstance(value, np.ndarray):   # numba freezes a global array too
            digest.update(name.encode() + value.tobytes())
        elif isinstance(value, type) and hasattr(value, '_fields'):   # a named tuple
            digest.update(f'{name}:{value.__module__}.{value.__qualname__}'
                          f'{value._fields!r}'.encode())
    _FINGERPRINTS[function] = digest.hexdigest()
    return _FINGERPRINTS[function]


def _module_proxy(module, names):
    """A module of `module`'s attributes among `names`, its functions compiled."""
    proxy = types.ModuleType(module.__name__)
    for name in names:
        if hasattr(module, name):
            value = getattr(module, name)
            compile_it = isinstance(value, (types.FunctionType,
                                            numba.core.registry.CPUDispatcher))
            setattr(proxy, name, compiled(value) if compile_it else value)
    return proxy


def compiled(function):
    """numba.njit(cache=True) of `function` as its source is, with every plain Python
    function it names compiled the same way; once per function object. A numba
    dispatcher (a function decorated with numba.njit elsewhere) is compiled anew from its
    Python function, under a fingerprinted name: its own cache entry is checked by
    numba against its file only, not against what it calls."""
    if isinstance(function, numba.core.registry.CPUDispatcher):
        function = function.py_func
    if function in _COMPILED:
        return _COMPILED[function]
    names = names_of(function.__code__)
    namespace = dict(function.__globals__)
    for key in names:
        value = namespace.get(key)
        if isinstance(value, (types.FunctionType, numba.core.registry.CPUDispatcher)):
            namespace[key] = compiled(value)
        elif isinstance(value, types.ModuleType) and value not in _UNCHANGED_MODULES:
            namespace[key] = _module_proxy(value, names)
    copy = types.FunctionType(function.__code__, namespace, function.__name__,
                              function.__defaults__, function.__closure__)
    copy.__qualname__ = f'{function.__qualname__}_{fingerprint(function)[:12]}'
    _COMPILED[function] = numba.njit(cache=True)(copy)
    return _COMPILED[function]


_SCHEME = hashlib.sha256(_code_bytes(compiled.__code__)
                         + _code_bytes(_module_proxy.__code__)).digest()


def method_function(method, name, private=()):
    """A method's code as a function `name` of `self`, to be called with a named tuple of
    the attributes it reads; a private attribute `_x` (in `private`) is read as `x`, a
    named tuple's field cannot start with _."""
    code = method.__code__
    code = code.replace(co_names=tuple(n[1:] if n in private else n for n in code.co_names))
    function = types.FunctionType(code, method.__globals__, name, method.__defaults__)
    function.__qualname__ = name
    return function


def with_globals(function, name, **values):
    """`function`'s code as a new function `name` that reads `values` as its globals
    (besides its module's): a template compiled once per set of values."""
    copy = types.FunctionType(function.__code__, {**function.__globals__, **values}, name,
                              function.__defaults__)
    copy.__qualname__ = name
    return copy
