<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>suspension_bringup</name>
  <version>0.1.0</version>
  <description>Bring-up of the adaptive-suspension stack: the in-process closed loop, the paper's scenarios, the bag recorder and the offline tools.</description>
  <maintainer email="maintainers@adaptive-suspension.org">Adaptive suspension maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>suspension_common</exec_depend>
  <exec_depend>suspension_msgs</exec_depend>
  <exec_depend>halfcar_sim</exec_depend>
  <exec_depend>road_profile_publisher</exec_depend>
  <exec_depend>adaptive_suspension_controller</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
