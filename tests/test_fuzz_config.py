"""The config loader fuzzed (hypothesis, bounded): arbitrary text, bytes and YAML
structures given to read_parameter_file and load_scenario either load or raise
ConfigError — never another exception; so do deep nesting and aliases (never a
RecursionError). A run name is refused or one folder under the output folder. Scalars
read as rcl reads them (compared with rcl itself)."""

import math
import os

import yaml
from hypothesis import HealthCheck, given, settings, strategies as st

from auv_bringup.scenario import NODES, check_run_name, load_scenario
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
    try:
        loaded = load_scenario(path).sections[section]
    except ConfigError as error:   # refused: the line names the file and a key written
        assert str(path) in str(error) and any(key in str(error) for key in flat), error
        return
    for key, value in flat.items():   # accepted: as written (a float stays that float)
        assert loaded[key] == value, (key, loaded[key], value)


# --- names, nesting and aliases, numbers as rcl reads them ---

@FUZZ
@given(name=st.one_of(st.text(max_size=300), st.sampled_from(['.', '..', '...', '../x', 'a/..',
                                                              '\x00', ' ', '\u2028', 'ok'])))
def test_a_run_name_is_refused_or_one_folder_under_the_output_folder(name):
    """Whatever the name, the run folder <out>/<name> is a child of <out> (so the runner's
    clean-up of <out>/<name>/bag stays inside it) and a file system takes the name."""
    try:
        check_run_name(name, 'runner.name')
    except ConfigError as error:
        assert str(error).startswith('runner.name: ') and '\n' not in str(error)
        return
    out = '/data/out'
    run_dir = os.path.normpath(os.path.join(out, name))
    assert os.path.dirname(run_dir) == out and os.path.basename(run_dir) == name
    assert 0 < len(name.encode('utf-8')) <= 255


@FUZZ
@given(depth=st.integers(1, 5000), kind=st.sampled_from(['[', '{k: ', '- ', 'k:\n']),
       alias=st.booleans())
def test_deep_nesting_and_aliases_are_one_error_never_a_recursion_error(tmp_path, depth, kind,
                                                                        alias):
    if kind == '[':
        text = '[' * depth + (']' if alias else '1]') + ']' * (depth - 1)
    elif kind == '{k: ':
        text = '{k: ' * depth + '1' + '}' * depth
    else:
        text = ''.join(' ' * (2 * i) + kind for i in range(depth)).rstrip(':\n') + ' 1\n'
    if alias:
        text = f'a: &a {text}\nb: *a\n' if kind in ('[', '{k: ') else f'x: &x 1\ny: *x\n{text}'
    path = tmp_path / 'deep.yaml'
    path.write_text(text)
    load(path)


# Scalars on which YAML 1.1 (PyYAML) and rcl disagree, and their neighbours.
SCALARS = ['1e3', '1E3', '1.0e308', '1e309', '-1e309', '1e-400', '5e-324', '1.e3', '.5',
           '+.5e-1', '0e5', '1_000', '1:30', '0b101', '0o10', '010', '-010', '09', '0x10',
           '0X1F', '0x1p3', '0x1.8P-1', '-0x10', 'inf', '-Infinity', 'NaN', '.inf', '-.Inf',
           '.NaN', 'nan', '-nan', '12e', 'e3', '1e', '0x', '+', '0.1.2', '9223372036854775807',
           '-9223372036854775808', '9223372036854775808', '2001-12-14', '2001-12-14t21:59:43Z',
           'yes', 'Off', 'y', 'N', 'oN', 'tRue', '~', 'null', 'NULL', '=', '<<', "'1e3'", '"5"',
           '1.5', '-0', '00', '+1', '1e+20']


def random_scalars(count, seed=13):
    """`count` number-like plain scalars (digits, signs, points, exponents, hex, words)."""
    import random
    rng = random.Random(seed)
    parts = ['', '-', '+', '0', '1', '7', '9', '.', 'e', 'E', 'e-', 'e+', 'x', 'p', 'f', '_',
             'inf', 'nan', '08', '00', '123']
    texts = set()
    while len(texts) < count:
        text = ''.join(rng.choice(parts) for _ in range(rng.randint(1, 5)))
        if text.strip('-+'):   # a lone sign would start a YAML sequence
            texts.add(text)
    return sorted(texts)


def rcl_reads(path, domain):
    """{name: value} of the parameters rcl reads from `path` (what a node given it with
    --params-file gets), through rclpy in this process: no graph, no other process."""
    import rclpy
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain, args=['--ros-args', '--params-file',
                                                        str(path)])
    try:
        node = rclpy.create_node('probe', context=context,
                                 automatically_declare_parameters_from_overrides=True,
                                 start_parameter_services=False)
        values = {name: node.get_parameter(name).value for name in node._parameters}
        node.destroy_node()
        return values
    finally:
        rclpy.shutdown(context=context)


def test_the_loader_reads_scalars_as_rcl_does(tmp_path):
    """Every scalar as a node given the file reads it (rcl: its booleans, then strtoll,
    then strtod, else a string); one difference by design: an integer beyond int64 stays
    an integer in the loader, which then refuses it naming the key (rcl: a double)."""
    from domains import domain_for
    texts = SCALARS + random_scalars(300)
    path = tmp_path / 'scalars.yaml'
    path.write_text('/**:\n  ros__parameters:\n'
                    + ''.join(f'    k{i}: {t}\n' for i, t in enumerate(texts)))
    ours = read_parameter_file(path)['/**']
    theirs = rcl_reads(path, domain_for('test_the_loader_reads_scalars_as_rcl_does'))
    wrong, beyond = [], 0
    for i, text in enumerate(texts):
        mine, rcl = ours[f'k{i}'], theirs[f'k{i}']
        if type(mine) is int and not -2 ** 63 <= mine < 2 ** 63:
            beyond += 1
            assert isinstance(rcl, float), (text, rcl)
            continue
        nan = isinstance(rcl, float) and math.isnan(rcl) and math.isnan(mine)
        if not (type(mine) is type(rcl) and (mine == rcl or nan)):
            wrong.append((text, mine, rcl))
    assert not wrong, f'(scalar, loader, rcl): {wrong}'
    assert beyond >= 1 and len(texts) > 300
    kinds = {type(v).__name__ for v in theirs.values()}
    assert {'int', 'float', 'str', 'bool'} <= kinds, kinds
