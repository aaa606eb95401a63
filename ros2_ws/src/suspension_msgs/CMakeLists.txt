cmake_minimum_required(VERSION 3.8)
project(suspension_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/RoadProfile.msg"
  "msg/HalfCarState.msg"
  "msg/PlantTruth.msg"
  "msg/PlantTruthBlock.msg"
  "msg/RoadProfileBlock.msg"
  "msg/ActuatorCommand.msg"
  "msg/ParameterEstimates.msg"
  "msg/SuspensionPerformance.msg"
  DEPENDENCIES std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
