cmake_minimum_required(VERSION 3.14)
project(spatial_ee_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Roster.msg"
  "msg/ControllersReady.msg"
  "msg/WindowStart.msg"
  "msg/WindowEnd.msg"
  "msg/EvalRequest.msg"
  "msg/EvalResult.msg"
  "msg/Genome.msg"
  "msg/MatingEvent.msg"
  "msg/GenerationStats.msg"
  "msg/LockstepStates.msg"
  "msg/LockstepCommands.msg"
  DEPENDENCIES builtin_interfaces
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
