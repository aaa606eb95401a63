<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS profile of the suspension stack: faster discovery of nodes that join a running graph.

  A participant that joins late learns of the ones already running only from their periodic
  announcement, every 3 s by default (measured here: 0.06-2.95 s before a publisher matched two
  running subscribers, most often 2.4-2.9 s). Announcing every 0.25 s brings that to 0.06-0.40 s
  (docs/realtime.md). A participant that stops announcing (a node killed with SIGKILL) is dropped
  from the graph after 3 s instead of the default 20 s (leaseDuration): the trust checks count the
  endpoints that claim a node's name, and a restarted node waits for its predecessor's to go (measured
  in docs/trust.md). Everything else stays at Fast DDS's defaults; ROS_AUTOMATIC_DISCOVERY_RANGE
  still applies. scripts/env.sh points FASTRTPS_DEFAULT_PROFILES_FILE (Fast DDS 2.x) and
  FASTDDS_DEFAULT_PROFILES_FILE (3.x) here unless you set them yourself.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="suspension_participant" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseDuration>
              <sec>3</sec>
              <nanosec>0</nanosec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>0</sec>
              <nanosec>250000000</nanosec>
            </leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
    <data_writer profile_name="suspension_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>50000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
