"""A plant apart from the autopilot's nominal vehicle, said in a scenario: `vehicle.*`
keys in the `plant` section reach the plant only, in the resolved scenario, in the batch
runner and through rcl's parameter-file rules (as the runner starts the nodes), and the
plant then really has the other coefficient."""

import os

import numpy as np
import pytest

from auv_batch.batch import BatchRun
from auv_bringup.scenario import load_scenario
from auv_common.params import config_dir

from domains import domain_for

SCENARIOS = os.path.join(config_dir(), 'scenarios')
THRUST_3X = os.path.join(SCENARIOS, 'plant_thrust_3x.yaml')
FINLIFT = os.path.join(SCENARIOS, 'plant_finlift_0.3x.yaml')


def test_plant_section_reaches_only_the_plant():
    scenario = load_scenario(THRUST_3X)
    assert scenario.node('plant')['vehicle.prop_thrust_nominal'] == pytest.approx(11.58)
    for node in ('autopilot', 'guidance', 'path'):
        assert scenario.node(node)['vehicle.prop_thrust_nominal'] == 3.86, node
    fins = load_scenario(FINLIFT)
    assert fins.node('plant')['vehicle.N_uudr'] == pytest.approx(-1.845)
    assert fins.node('autopilot')['vehicle.N_uudr'] == -6.15
    run = BatchRun(scenario)
    assert run.plant.vehicle.prop_thrust_nominal == pytest.approx(11.58)
    assert run.autopilot.vehicle.prop_thrust_nominal == 3.86
    # Layered after another scenario's conditions, it keeps them (path, start).
    turn = load_scenario([os.path.join(SCENARIOS, 'turn120_climb.yaml'), THRUST_3X])
    assert turn.node('path')['path.segment_types'] == ['line', 'line', 'line']
    assert turn.node('plant')['vehicle.prop_thrust_nominal'] == pytest.approx(11.58)


def test_the_plant_has_three_times_the_thrust():
    """At the same relative speed the plant needs 1/sqrt(3) of the nominal rpm."""
    def steady_rpm(path):
        scenario = load_scenario(path, overrides={'runner': {'duration': 60.0}})
        result = BatchRun(scenario, fast=True).run(stop_on_complete=False)
        late = result.t > 45.0
        assert abs(result.nu_r[late, 0].mean() - 1.0) < 0.02       # both hold u_rd
        return result.actuators[late, 0].mean()
    ratio = steady_rpm(THRUST_3X) / steady_rpm(None)
    assert ratio == pytest.approx(1.0 / np.sqrt(3.0), rel=0.05)


def test_ros_parameter_file_gives_each_node_its_vehicle(tmp_path, monkeypatch):
    """The resolved scenario file (what the runner passes with --params-file): rcl gives
    the plant node its section's value over /**, and the autopilot the nominal one."""
    import rclpy
    from rclpy.node import Node
    monkeypatch.setenv('ROS_LOG_DIR', str(tmp_path / 'ros-log'))
    path = load_scenario(THRUST_3X).write(tmp_path / 'scenario.yaml')
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_for('plant-vehicle-params'),
               args=['--ros-args', '--params-file', str(path)])
    try:
        values = {}
        for name in ('plant', 'autopilot'):
            node = Node(name, namespace='/auv', context=context,
                        start_parameter_services=False)
            node.declare_parameter('vehicle.prop_thrust_nominal', 0.0)
            values[name] = node.get_parameter('vehicle.prop_thrust_nominal').value
            node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
    assert values == {'plant': pytest.approx(11.58), 'autopilot': 3.86}
