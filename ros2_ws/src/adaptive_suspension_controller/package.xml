<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>adaptive_suspension_controller</name>
  <version>0.1.0</version>
  <description>Adaptive active-suspension control of the half car (the paper's leakage law and the gradient, sigma- and e-modification laws) and the suspension performance monitor: pure cores and ROS nodes.</description>
  <maintainer email="maintainers@adaptive-suspension.org">Adaptive suspension maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>suspension_common</exec_depend>
  <exec_depend>suspension_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>halfcar_sim</test_depend>
  <test_depend>road_profile_publisher</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
