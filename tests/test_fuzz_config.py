"""The config loader fuzzed (hypothesis, bounded): arbitrary text, bytes and YAML
structures given to read_parameter_file and load_scenario either load or raise
ConfigError — never another exception."""

import math

import yaml
from hypothesis import HealthCheck, given, settings, strategies as st

from auv_bringup.scenario import NODES, load_scenario
from auv_common.params import ConfigError, merge_parameter_files, default_files, \
    read_parameter_file

FUZZ = settings(max_examples=60, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])
DEFAULTS = merge_parameter_files(default_files())
REAL_KEYS = sorted({key for values in DEFAULTS.values() for key in values})

scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8),
                    st.sampled_from([0, 0.0, -1.0, 1e300, 1e-300, '', 'nan', '.inf']))
values = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=8), st.dictionaries(st.text(max_size=6), inner, max_size=3)),
    max_leaves=12)
keys = st.one_of(st.sampled_from(REAL_KEYS), st.text(max_size=10))
sections = st.one_of(st.sampled_from(list(NODES) + ['/**', '/**/plant', '/auv/path']),
                     st.text(max_size=8))


def nested(flat):
    tree = {}
    for dotted, value in flat.items():
        node = tree
        *parents, leaf = str(dotted).split('.')
        for part in parents:
            child = node.get(part)
            if not isinstance(child, dict):
                child = node[part] = {}
            node = child
        node[leaf] = value
    return tree


def load(path):
    try:
        read_parameter_file(path)
        load_scenario(path)
    except ConfigError as error:
        assert str(path) in str(error) or 'overrides' in str(error), str(error)


@FUZZ
@given(text=st.text(max_size=300))
def test_arbitrary_text(tmp_path, text):
    path = tmp_path / 'text.yaml'
    path.write_text(text, encoding='utf-8')
    load(path)


@FUZZ
@given(data=st.binary(max_size=300))
def test_arbitrary_bytes(tmp_path, data):
    path = tmp_path / 'bytes.yaml'
    path.write_bytes(data)
    load(path)


@FUZZ
@given(tree=st.dictionaries(sections, st.one_of(
    st.fixed_dictionaries({'ros__parameters': st.dictionaries(keys, values, max_size=4)
                           .map(nested)}), values), max_size=3))
def test_arbitrary_structures(tmp_path, tree):
    path = tmp_path / 'tree.yaml'
    path.write_text(yaml.safe_dump(tree, allow_unicode=True), encoding='utf-8')
    load(path)


@FUZZ
@given(section=st.sampled_from(['plant', 'path', 'guidance', 'autopilot', 'recorder',
                                'replay', 'runner', '/**']),
       picks=st.lists(st.tuples(st.integers(0, 10**6), st.floats(-1e6, 1e6)), min_size=1,
                      max_size=3))
def test_real_keys_with_random_numbers(tmp_path, section, picks):
    """Numbers of the right type but any value, on the real keys of a section: the
    package checks must answer every one with ConfigError or accept it."""
    own = sorted(k for k, v in DEFAULTS.get(section, {}).items()
                 if isinstance(v, float) or (isinstance(v, list) and v
                                             and isinstance(v[0], float)))
    flat = {}
    for index, number in picks:
        key = own[index % len(own)]
        default = DEFAULTS[section][key]
        flat[key] = ([number] * len(default) if isinstance(default, list) else number)
    path = tmp_path / 'numbers.yaml'
    path.write_text(yaml.safe_dump({section: {'ros__parameters': nested(flat)}}))
    load(path)
    assert all(math.isfinite(n) for _, n in picks)
