<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>auv_bringup</name>
  <version>0.1.0</version>
  <description>Starts the REMUS-100 path-following graph: its launch description, the runner, the scenario files, the ENU view.</description>
  <maintainer email="maintainers@remus-pathfollow.org">REMUS path-following maintainers</maintainer>
  <license>Apache-2.0</license>

  <build_depend>auv_common</build_depend>
  <exec_depend>auv_common</exec_depend>
  <exec_depend>auv_dynamics</exec_depend>
  <exec_depend>auv_path</exec_depend>
  <exec_depend>auv_guidance</exec_depend>
  <exec_depend>auv_controller</exec_depend>
  <exec_depend>auv_bag</exec_depend>
  <exec_depend>auv_eval</exec_depend>
  <exec_depend>auv_ident</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>launch_xml</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
