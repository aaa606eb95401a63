<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>halfcar_sim</name>
  <version>0.1.0</version>
  <description>Half-car plant of the adaptive-suspension paper (non-linear springs, piecewise dampers, tyres): pure RK4 core and a fixed-rate simulator node (lockstep or real time).</description>
  <maintainer email="maintainers@adaptive-suspension.org">Adaptive suspension maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>suspension_common</exec_depend>
  <exec_depend>suspension_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-scipy</test_depend>
  <test_depend>road_profile_publisher</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
