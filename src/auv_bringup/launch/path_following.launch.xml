<?xml version="1.0"?>
<!--
  The path-following graph: recorder (optional), autopilot, guidance, path, the simulated
  plant (optional: a vehicle's driver takes its place), the REP-103 view for RViz /
  Foxglove (optional) and the live view, the graph's topics on a Foxglove WebSocket
  (optional). One description for both ways of starting it:

    ros2 launch auv_bringup path_following.launch.xml scenario:=my_run.yaml
    python -m auv_bringup.run my_run.yaml      (the runner reads this very file)

  Every node gets the scenario file (ROS 2 parameter file: sections /**/<node>); every
  parameter it does not set has its default in share/auv_common/config. What makes the
  run a whole is set here, after the scenario file (so these arguments win over it):
  the mission's end (end, stop_at_end, duration), the plant's start gate (the graph's
  odometry listeners), the recorder's (the graph's answers) and, when it records, the
  nodes' (recorded_by: each listens to odometry once the recorder's subscriptions to its
  answers have matched). With stop_at_end the
  plant holds the path's last instant and exits; every node has on_exit="shutdown", so
  the launch ends with it (and with any node that dies). The switches given to nodes go
  through $(if X true false): a boolean argument given as 1 or 0 is still a bool to the
  node, not an integer (launch reads a value with YAML). docs/graph.md.
-->
<launch>
  <arg name="scenario" default="$(find-pkg-share auv_bringup)/scenarios/paper_method1.yaml"
       description="parameter file of the run: a shipped scenario, installed resolved (share/auv_bringup/scenarios), or your own (resolved: python -m auv_bringup.scenario --resolve)"/>
  <arg name="namespace" default="auv" description="namespace of the graph's nodes and topics"/>
  <arg name="use_sim_time" default="true"
       description="true: the nodes follow /clock (the simulated plant's); false: the wall clock (a real vehicle)"/>
  <arg name="plant" default="true"
       description="start the simulated plant; false when a vehicle's driver publishes odometry and water_velocity"/>
  <arg name="record" default="false" description="record the graph's topics to an MCAP bag (recorder.output)"/>
  <arg name="recorder_prefix" default="" description="command prefix of the recorder, e.g. 'nice -n 10'"/>
  <arg name="view" default="false"
       description="start enu_view: odometry, path and markers in ENU/FLU (REP-103) for RViz and Foxglove"/>
  <arg name="live" default="false"
       description="start live_view: the graph's topics on a Foxglove WebSocket, ws://127.0.0.1:8765 (live_view.host, live_view.port)"/>
  <arg name="end" default="stop"
       description="the mission's end (mission.end_behaviour of every node): stop (propeller stopped, fins neutral) or loiter (circle the path's end)"/>
  <arg name="stop_at_end" default="$(equals $(var end) stop)"
       description="true: the simulation ends at the path's end (the plant holds that instant and exits, the launch ends, exit 0); false: it goes on until duration or Ctrl-C"/>
  <arg name="duration" default="0"
       description="simulated s after which the plant stops and the launch ends (exit 0); 0: no limit"/>

  <group>
    <push-ros-namespace namespace="$(var namespace)"/>
    <!-- The graph's answers (auv_common.interfaces.ANSWERS of the nodes started here):
         the recorder subscribes to odometry, and so lets the plant start, once it hears
         them, and it stops once their publishers have gone (the last safe command). The
         nodes' side of it is recorded_by (below): each of them subscribes to odometry
         only once its answers' publishers have matched the recorder's subscriptions (the
         answers are volatile: a late ros2 topic echo gets the current instant). -->
    <node pkg="auv_bag" exec="recorder" name="recorder" if="$(var record)"
          launch-prefix="$(var recorder_prefix)" output="screen" on_exit="shutdown">
      <param from="$(var scenario)"/>
      <param name="use_sim_time" value="$(if $(var use_sim_time) true false)"/>
      <param name="scenario_file" value="$(var scenario)"/>
      <!-- One substitution for the whole list: launch_xml reads the raw text with YAML
           first and then substitutes each item, so an item that is empty without the
           view would be an empty topic name. -->
      <param name="graph_answers"
             value="$(if $(var view) '[target, path/errors, guidance/reference, actuator_cmd, wrench_cmd, enu/odometry]' '[target, path/errors, guidance/reference, actuator_cmd, wrench_cmd]')"/>
    </node>
    <node pkg="auv_controller" exec="autopilot" name="autopilot" output="screen" on_exit="shutdown">
      <param from="$(var scenario)"/>
      <param name="use_sim_time" value="$(if $(var use_sim_time) true false)"/>
      <param name="mission.end_behaviour" value="$(var end)"/>
      <param name="recorded_by" value="$(if $(var record) recorder)"/>
    </node>
    <node pkg="auv_guidance" exec="guidance" name="guidance" output="screen" on_exit="shutdown">
      <param from="$(var scenario)"/>
      <param name="use_sim_time" value="$(if $(var use_sim_time) true false)"/>
      <param name="mission.end_behaviour" value="$(var end)"/>
      <param name="recorded_by" value="$(if $(var record) recorder)"/>
    </node>
    <node pkg="auv_path" exec="path" name="path" output="screen" on_exit="shutdown">
      <param from="$(var scenario)"/>
      <param name="use_sim_time" value="$(if $(var use_sim_time) true false)"/>
      <param name="mission.end_behaviour" value="$(var end)"/>
      <param name="recorded_by" value="$(if $(var record) recorder)"/>
    </node>
    <node pkg="auv_bringup" exec="enu_view" name="enu_view" if="$(var view)" output="screen"
          on_exit="shutdown">
      <param from="$(var scenario)"/>
      <param name="use_sim_time" value="$(if $(var use_sim_time) true false)"/>
      <param name="recorded_by" value="$(if $(var record) recorder)"/>
    </node>
    <!-- The live view takes what comes (best effort). It listens to odometry too, so the
         plant counts it among the graph's listeners (else the plant could start before
         the recorder listens, and the bag would miss the first instants). -->
    <node pkg="auv_bringup" exec="live_view" name="live_view" if="$(var live)" output="screen"
          on_exit="shutdown">
      <param from="$(var scenario)"/>
      <param name="use_sim_time" value="$(if $(var use_sim_time) true false)"/>
    </node>
    <!-- The plant owns /clock and runs on the wall clock (use_sim_time false, its own).
         It holds t_0 until the graph's other nodes listen to odometry: path, guidance,
         autopilot, the recorder, enu_view and live_view when they run. -->
    <node pkg="auv_dynamics" exec="plant" name="plant" if="$(var plant)" output="screen"
          on_exit="shutdown">
      <param from="$(var scenario)"/>
      <param name="graph_subscribers"
             value="$(if $(var record) $(if $(var view) $(if $(var live) 6 5) $(if $(var live) 5 4)) $(if $(var view) $(if $(var live) 5 4) $(if $(var live) 4 3)))"/>
      <param name="stop_at_path_end" value="$(if $(var stop_at_end) true false)"/>
      <param name="duration" value="$(var duration)"/>
      <param name="exit_at_end" value="true"/>
    </node>
  </group>
</launch>
