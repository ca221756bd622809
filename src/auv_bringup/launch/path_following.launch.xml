<?xml version="1.0"?>
<!--
  The path-following graph: recorder (optional), autopilot, guidance, path, the simulated
  plant (optional: a vehicle's driver takes its place) and the REP-103 view for RViz /
  Foxglove (optional). One description for both ways of starting it:

    ros2 launch auv_bringup path_following.launch.xml scenario:=my_run.yaml
    python -m auv_bringup.run my_run.yaml      (the runner reads this very file)

  Every node gets the scenario file (ROS 2 parameter file: sections /**/<node>); every
  parameter it does not set has its default in share/auv_common/config.
-->
<launch>
  <arg name="scenario" default="$(find-pkg-share auv_common)/config/scenarios/paper_method1.yaml"
       description="parameter file of the run: a scenario of config/scenarios, or the runner's resolved scenario.yaml"/>
  <arg name="namespace" default="auv" description="namespace of the graph's nodes and topics"/>
  <arg name="use_sim_time" default="true"
       description="true: the nodes follow /clock (the simulated plant's); false: the wall clock (a real vehicle)"/>
  <arg name="plant" default="true"
       description="start the simulated plant; false when a vehicle's driver publishes odometry and water_velocity"/>
  <arg name="record" default="false" description="record the graph's topics to an MCAP bag (recorder.output)"/>
  <arg name="recorder_prefix" default="" description="command prefix of the recorder, e.g. 'nice -n 10'"/>
  <arg name="view" default="false"
       description="start enu_view: odometry, path and markers in ENU/FLU (REP-103) for RViz and Foxglove"/>

  <group>
    <push-ros-namespace namespace="$(var namespace)"/>
    <node pkg="auv_bag" exec="recorder" name="recorder" if="$(var record)"
          launch-prefix="$(var recorder_prefix)" output="screen">
      <param from="$(var scenario)"/>
      <param name="use_sim_time" value="$(var use_sim_time)"/>
      <param name="scenario_file" value="$(var scenario)"/>
    </node>
    <node pkg="auv_controller" exec="autopilot" name="autopilot" output="screen">
      <param from="$(var scenario)"/>
      <param name="use_sim_time" value="$(var use_sim_time)"/>
    </node>
    <node pkg="auv_guidance" exec="guidance" name="guidance" output="screen">
      <param from="$(var scenario)"/>
      <param name="use_sim_time" value="$(var use_sim_time)"/>
    </node>
    <node pkg="auv_path" exec="path" name="path" output="screen">
      <param from="$(var scenario)"/>
      <param name="use_sim_time" value="$(var use_sim_time)"/>
    </node>
    <node pkg="auv_bringup" exec="enu_view" name="enu_view" if="$(var view)" output="screen">
      <param from="$(var scenario)"/>
      <param name="use_sim_time" value="$(var use_sim_time)"/>
    </node>
    <!-- The plant owns /clock and runs on the wall clock (use_sim_time false, its own). -->
    <node pkg="auv_dynamics" exec="plant" name="plant" if="$(var plant)" output="screen">
      <param from="$(var scenario)"/>
    </node>
  </group>
</launch>
