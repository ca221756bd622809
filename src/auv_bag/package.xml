<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>auv_bag</name>
  <version>0.1.0</version>
  <description>Records the graph to rosbag2 (MCAP) bags, reads them back, replays and reindexes them.</description>
  <maintainer email="maintainers@remus-pathfollow.org">REMUS path-following maintainers</maintainer>
  <license>Apache-2.0</license>

  <build_depend>auv_common</build_depend>
  <exec_depend>auv_common</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
