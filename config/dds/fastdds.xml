<?xml version="1.0" encoding="UTF-8" ?>
<!--
  The Fast DDS profile every node of the project starts with (auv_common.ros_io.
  use_dds_profile; a FASTRTPS_DEFAULT_PROFILES_FILE already set in the environment wins).
  One setting: a reliable writer's heartbeat period, 0.1 s instead of Fast DDS's 3 s.
  A reliable reader acknowledges, and asks for what it missed, only when a heartbeat
  comes. At 3 s a sample a busy reader lost (a loaded recorder) came back 90 instants
  later at x30, and a stopping node's wait for its acknowledgements mostly ran out.
  ROS QoS (reliability, durability, history, depth) is still set by each node.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <data_writer profile_name="auv_reliable_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>100000000</nanosec>
      </heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
