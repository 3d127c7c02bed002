<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS profile of the bench's own processes (scripts/ros_env.sh sets FASTRTPS_DEFAULT_PROFILES_FILE
  to this file unless it is set already). Only the reliable writers' heartbeat period changes:
  100 ms instead of Fast DDS's 3 s. A node waits for its readers' acknowledgements before it exits
  (ffr_ros.qos.wait_for_acks), and a reader acknowledges on a heartbeat, so with 3 s every node's
  exit took up to 3 s (measured: the controller 1.9 s after the plant's last tick); a sample a
  reader missed is also repaired within 100 ms instead of seconds. The cost is one small
  heartbeat message per writer and reader pair every 100 ms.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <data_writer profile_name="ffr_bench_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
