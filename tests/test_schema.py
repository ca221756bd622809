"""One typed schema per component (auv_common.schema): the number check of the whole
project, the gains' schemas and what is derived from them: a node's declarations (with
the range of a bounded gain in its ParameterDescriptor: `ros2 param describe` shows it),
its start-up check, the scenario loader's check, and config/ as the one place of the
defaults (every Spec has a default, every default of the node's file a Spec)."""

import math

import pytest

from auv_bringup.scenario import load_scenario
from auv_common.params import ConfigError, config_dir, node_defaults, read_parameter_file
from auv_common.schema import Schema, Spec, build, number, param
from auv_guidance.guidance_node import PARAMETERS as GUIDANCE, check_parameters
from auv_guidance.ilos import ClassicILOSGains, ImprovedILOSGains
from auv_guidance.laws import REGISTRY
from auv_guidance.projected_ilos import ProjectedILOSGains
from test_parameters_runtime import Parameters


@pytest.mark.parametrize('value, message', [
    (True, 'x must be a number, got True'), (False, 'x must be a number, got False'),
    ('1.0', "x must be a number, got '1.0'"), (None, 'x must be a number, got None'),
    (math.nan, 'x must be finite, got nan'), (-math.inf, 'x must be finite, got -inf'),
    ([1.0], 'x must be a number, got [1.0]')])
def test_number_refuses_what_is_not_a_finite_number(value, message):
    with pytest.raises(ConfigError) as error:
        number(value, 'x')
    assert str(error.value) == message


def test_number_takes_an_int_for_a_float_and_holds_its_bound():
    assert number(2, 'x') == 2.0 and isinstance(number(2, 'x'), float)
    assert number(0.0, 'x', low=0.0) == 0.0
    with pytest.raises(ConfigError, match=r'^x must be > 0, got 0.0$'):
        number(0, 'x', low=0.0, low_open=True)
    with pytest.raises(ConfigError, match=r'^x must be in \[0, 1\), got 1.0$'):
        number(1.0, 'x', low=0.0, high=1.0, high_open=True)
    assert number(math.inf, 'x', finite=False) == math.inf
    with pytest.raises(ConfigError, match='x must be an integer, got 2.0'):
        number(2.0, 'x', integer=True)
    assert number(3, 'x', integer=True) == 3


def test_a_gains_schema_is_its_fields_and_builds_the_gains():
    schema = Schema.of(ImprovedILOSGains, 'improved.')
    assert list(schema) == ['u_rd', 'improved.k3', 'improved.k4', 'improved.delta_theta',
                            'improved.delta_psi', 'improved.delta_z', 'improved.delta_y']
    assert schema['improved.k3'].low == 0.0 and not schema['improved.k3'].low_open
    assert schema['improved.delta_psi'].text() == \
        'improved ILOS: horizontal look-ahead Delta_psi, m (> 0)'
    params = {k: 1 for k in schema}
    gains = build(ImprovedILOSGains, 'improved.', params, 'src')
    assert gains == ImprovedILOSGains(1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
    with pytest.raises(ConfigError, match='^src: missing improved.k4$'):
        build(ImprovedILOSGains, 'improved.',
              {k: v for k, v in params.items() if k != 'improved.k4'}, 'src')


def test_merging_two_different_specs_of_one_name_is_refused():
    a = Schema({'x': Spec('x', 'm', low=0.0)})
    assert (a | {'x': Spec('x', 'm', low=0.0)})['x'] == a['x']
    with pytest.raises(ValueError, match='parameter x has two different specs'):
        a | {'x': Spec('x', 'm', low=1.0)}


def test_the_descriptor_of_a_bounded_gain_carries_its_range_closed():
    descriptor = GUIDANCE.descriptor('improved.delta_psi')
    (fp_range,) = descriptor.floating_point_range
    assert (fp_range.from_value, fp_range.to_value) == (0.0, math.inf)
    assert descriptor.description.endswith('(> 0) [dynamic]') and not descriptor.read_only
    law = GUIDANCE.descriptor('law')
    assert law.read_only and not law.floating_point_range and '[read-only: ' in law.description


def test_the_guidance_schema_is_the_registered_laws_and_config_has_each_default():
    """Every registered law's gains are declared; every Spec has its default in config/;
    every key of config/guidance.yaml's guidance section has a Spec."""
    for entry in REGISTRY.values():
        assert set(Schema.of(entry.gains, f'{entry.section}.')) <= set(GUIDANCE)
    defaults = node_defaults('guidance')
    assert [name for name in GUIDANCE if name not in defaults] == []
    own = read_parameter_file(f'{config_dir()}/guidance.yaml')['guidance']
    assert sorted(set(own) - set(GUIDANCE)) == []
    assert check_parameters(defaults).law.gains == ImprovedILOSGains.from_parameters(defaults)


@pytest.mark.parametrize('gains, prefix', [(ImprovedILOSGains, 'improved.'),
                                           (ClassicILOSGains, 'classic.'),
                                           (ProjectedILOSGains, 'projected.')])
def test_each_gain_is_bounded_and_each_bound_is_checked(gains, prefix):
    defaults = node_defaults('guidance')
    for name, spec in Schema.of(gains, prefix).items():
        assert spec.low is not None, name
        bad = spec.low if spec.low_open else spec.low - 1.0
        with pytest.raises(ConfigError, match=f'^g: {name} must be >'):
            build(gains, prefix, {**defaults, name: bad}, 'g')


def test_a_bool_for_a_gain_is_refused_with_the_same_line_everywhere():
    """The core (from_parameters), the node's start-up check and the scenario loader all
    say '<name> must be a number, got True' (the project's one number check)."""
    line = 'improved.k3 must be a number, got True'
    defaults = node_defaults('guidance')
    with pytest.raises(ConfigError) as core:
        ImprovedILOSGains.from_parameters({**defaults, 'improved.k3': True}, 'g')
    with pytest.raises(ConfigError) as node:
        check_parameters({**defaults, 'improved.k3': True})
    with pytest.raises(ConfigError) as scenario:
        load_scenario(overrides={'guidance': {'improved.k3': True}})
    assert str(core.value) == f'g: {line}'
    assert str(node.value) == f'guidance: {line}'
    assert str(scenario.value) == f'overrides: guidance.{line}'


def test_param_is_a_field_without_a_default():
    import dataclasses

    @dataclasses.dataclass(frozen=True)
    class Gains:
        k: float = param('a gain', '1/s', low=0.0, low_open=True)

    (f,) = dataclasses.fields(Gains)
    assert f.default is dataclasses.MISSING and f.metadata['spec'].unit == '1/s'


def test_a_hand_started_node_describes_a_bounded_gain_and_refuses_beyond_with_its_line(
        launcher, ros_node):
    """describe_parameters (what `ros2 param describe` asks) gives the range; a set beyond
    it, or of a bool, is refused with the schema's line, not rclpy's 'out of range' or
    'Wrong parameter type'; a bool for the gain at start is one line, exit 2."""
    launcher.start('auv_guidance', 'guidance', name='g_describe', remaps={'__ns': '/gdesc'})
    g = Parameters(ros_node, '/gdesc/guidance')
    future = g.client.describe_parameters(['improved.delta_psi', 'improved.k3', 'law'])
    assert ros_node.spin_until(future.done, 30.0)
    psi, k3, law = future.result().descriptors
    assert [(r.from_value, r.to_value) for r in psi.floating_point_range] == [(0.0, math.inf)]
    assert [(r.from_value, r.to_value) for r in k3.floating_point_range] == [(0.0, math.inf)]
    assert psi.description == 'improved ILOS: horizontal look-ahead Delta_psi, m (> 0) [dynamic]'
    assert law.read_only and not law.floating_point_range
    result = g.set('improved.k3', -0.5)
    assert not result.successful
    assert result.reason == 'guidance node parameters: improved.k3 must be >= 0, got -0.5'
    result = g.set('improved.delta_psi', 0.0)   # in the descriptor's closed range, not > 0
    assert result.reason == 'guidance node parameters: improved.delta_psi must be > 0, got 0.0'
    result = g.set('improved.k3', True)   # the schema's line, not rclpy's 'Wrong type'
    assert not result.successful
    assert result.reason == 'guidance node parameters: improved.k3 must be a number, got True'
    result = g.set('improved.k3', 'high')
    assert result.reason == "guidance node parameters: improved.k3: expected double, got " \
        "string ('high')"
    assert g.get(['improved.k3', 'improved.delta_psi']) == {'improved.k3': 0.02,
                                                            'improved.delta_psi': 6.0}
    bad = launcher.start('auv_guidance', 'guidance', name='g_bool',
                         parameters={'improved.k3': True}, remaps={'__ns': '/gbool'})
    assert bad.popen.wait(30.0) == 2
    text = open(bad.log_path, encoding='utf-8').read()
    assert 'guidance node parameters: improved.k3 must be a number, got True' in text, text
    assert 'Traceback' not in text
    out_of_range = launcher.start('auv_guidance', 'guidance', name='g_range',
                                  parameters={'improved.delta_psi': -1.0},
                                  remaps={'__ns': '/grange'})
    assert out_of_range.popen.wait(30.0) == 2
    text = open(out_of_range.log_path, encoding='utf-8').read()
    assert 'improved.delta_psi must be > 0, got -1.0' in text and 'out of range' not in text


def test_the_autopilot_schema_is_the_registered_laws_and_config_has_each_default():
    from auv_controller.autopilot import REGISTRY as AUTOPILOT_LAWS
    from auv_controller.autopilot_node import PARAMETERS as AUTOPILOT
    for entry in AUTOPILOT_LAWS.values():
        assert set(Schema.of(entry.gains, f'{entry.section}.')) <= set(AUTOPILOT)
    defaults = node_defaults('autopilot')
    assert [name for name in AUTOPILOT if name not in defaults] == []
    own = read_parameter_file(f'{config_dir()}/autopilot.yaml')['autopilot']
    assert sorted(set(own) - set(AUTOPILOT)) == []
    (authority,) = AUTOPILOT.descriptor('basmc_aware.authority').floating_point_range
    assert (authority.from_value, authority.to_value) == (0.0, 1.0)
    assert AUTOPILOT['pid.yaw.kp'].low == 0.0 and AUTOPILOT['control_period'].low == 0.0


def test_a_bool_for_an_autopilot_gain_is_refused_with_the_same_line_everywhere():
    from auv_controller.autopilot_node import check_parameters as autopilot_check
    from auv_controller.basmc import BASMCGains
    defaults = node_defaults('autopilot')
    line = 'basmc.k13 must be a number, got True'
    with pytest.raises(ConfigError) as core:
        BASMCGains.from_parameters({**defaults, 'basmc.k13': True}, 'a')
    with pytest.raises(ConfigError) as node:
        autopilot_check({**defaults, 'basmc.k13': True}, 'autopilot')
    with pytest.raises(ConfigError) as scenario:
        load_scenario(overrides={'autopilot': {'basmc.k13': True}})
    with pytest.raises(ConfigError) as direct:
        BASMCGains.paper(0.3, 5.0).__class__(**{**BASMCGains.paper(0.3, 5.0).__dict__,
                                                'k13': True})
    assert str(core.value) == f'a: {line}'
    assert str(node.value) == f'autopilot: {line}'
    assert str(scenario.value) == f'overrides: autopilot.{line}'
    assert str(direct.value) == line


@pytest.mark.parametrize('node, module, config', [
    ('guidance', 'auv_guidance.guidance_node', 'guidance.yaml'),
    ('autopilot', 'auv_controller.autopilot_node', 'autopilot.yaml'),
    ('path', 'auv_path.path_node', 'path.yaml'),
    ('plant', 'auv_dynamics.plant_node', 'plant.yaml'),
    ('recorder', 'auv_bag.recorder_node', 'recording.yaml'),
    ('replay', 'auv_bag.replay_node', 'recording.yaml'),
    ('maneuvers', 'auv_ident.maneuvers_node', 'ident.yaml'),
    ('live_view', 'auv_bringup.live_view_node', 'recording.yaml')])
def test_a_node_schema_and_config_cover_each_other(node, module, config):
    """Every parameter of the node's Schema has its default in config/, every key of its
    own section has a Spec (but rclpy's use_sim_time), and the defaults pass the
    schema's check."""
    import importlib
    schema = importlib.import_module(module).PARAMETERS
    assert isinstance(schema, Schema)
    defaults = node_defaults(node)
    assert [name for name in schema if name not in defaults] == []
    own = read_parameter_file(f'{config_dir()}/{config}').get(node, {})
    assert sorted(set(own) - set(schema) - {'use_sim_time'}) == []   # rclpy declares it
    schema.check(defaults, node)


def test_the_runner_schema_and_config_cover_each_other_and_its_bounds_are_checked():
    """Every runner parameter has a Spec and a default in config/run.yaml; the loader
    refuses a value beyond a Spec's bound with one line naming the key and the bound."""
    from auv_bringup.scenario import RUNNER
    own = read_parameter_file(f'{config_dir()}/run.yaml')['runner']
    assert sorted(own) == sorted(RUNNER)
    for key, value, bound in [('duration', 0.0, 'must be > 0, got 0.0'),
                              ('discovery_time', -1.0, 'must be > 0, got -1.0'),
                              ('recorder_nice', -1, 'must be in [0, 19], got -1'),
                              ('recorder_nice', 20, 'must be in [0, 19], got 20')]:
        with pytest.raises(ConfigError) as error:
            load_scenario(overrides={'runner': {key: value}})
        assert str(error.value) == f'defaults: runner.{key}: {bound}'
    assert load_scenario(overrides={'runner': {'recorder_nice': 19}}).runner[
        'recorder_nice'] == 19


def test_the_plant_core_current_sensors_and_uncertainty_check_with_their_specs():
    """PlantConfig, the current, the uncertainty schedule and the sensor model check their
    settings with the plant's Specs, however they are made (from parameters or directly):
    one line naming the key and the bound, a bool not taken for a number; the node's
    descriptors carry the bounds."""
    import dataclasses as dc

    from auv_dynamics.current import ConstantCurrent
    from auv_dynamics.plant import PlantConfig
    from auv_dynamics.plant_node import PARAMETERS as PLANT
    from auv_dynamics.sensors import SensorConfig
    from auv_dynamics.uncertainty import MultiplierSchedule
    calm = PlantConfig.still_water()
    for changes, line in [({'current_seed': -1}, 'current.seed must be >= 0, got -1'),
                          ({'integration_step': 0.0}, 'integration_step must be > 0, got 0.0'),
                          ({'initial_nu': (0.0,) * 5}, 'initial.nu must be 6 finite numbers'),
                          ({'initial_rpm': True}, 'initial.rpm must be a number, got True'),
                          ({'model': 'linear'}, "model must be one of ('coupled', "
                                                "'decoupled'), got 'linear'")]:
        with pytest.raises(ConfigError) as error:
            dc.replace(calm, **changes).check()
        assert str(error.value).startswith(line), error.value
    with pytest.raises(ConfigError, match=r'^uncertainty\.multipliers\[0\] must be a number, '
                                          r'got True$'):
        MultiplierSchedule([0.0], [True])
    with pytest.raises(ConfigError, match=r'^current\.velocity\[1\] must be finite, got nan$'):
        ConstantCurrent([0.0, math.nan, 0.0])
    defaults = node_defaults('plant')
    with pytest.raises(ConfigError, match=r'^sensors\.dvl\.dropout must be in \[0, 1\), '
                                          r'got 1\.0$'):
        SensorConfig.from_parameters({**defaults, 'sensors.dvl.dropout': 1.0})
    assert SensorConfig.from_parameters(defaults).of('gyro')['rate'] == 10.0
    (rate,) = PLANT.descriptor('sensors.gyro.rate').floating_point_range
    assert (rate.from_value, rate.to_value) == (0.0, math.inf)
    (seed,) = PLANT.descriptor('current.seed').integer_range
    assert seed.from_value == 0
    assert PLANT['uncertainty.multipliers'].bound() == 'each > 0'
    assert PLANT['current.velocity'].bound() == '3 numbers'


@pytest.mark.parametrize('parameters, line', [
    ({'use_sim_time': True}, 'plant: use_sim_time: must be false: the plant publishes /clock'),
    ({'sensors.gyro.rate': 0.0},
     'plant node parameters: sensors.gyro.rate must be > 0, got 0.0'),
    ({'current.seed': -3}, 'plant node parameters: current.seed must be >= 0, got -3')])
def test_a_hand_started_plant_refuses_a_bad_value_in_one_line(launcher, parameters, line):
    """The plant's Specs (and its use_sim_time rule, the scenario loader's too) at the start
    of a plant started by hand: exit 2, one line, no traceback, not rclpy's range error."""
    key = next(iter(parameters)).replace('.', '_')
    bad = launcher.start('auv_dynamics', 'plant', name=f'p_{key}', parameters=parameters,
                         remaps={'__ns': f'/pbad_{key}'})
    assert bad.popen.wait(30.0) == 2
    text = open(bad.log_path, encoding='utf-8').read()
    assert line in text, text
    assert 'Traceback' not in text and 'out of range' not in text
