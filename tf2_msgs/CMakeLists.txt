# tf2_msgs/msg/TFMessage only, as ROS 2 Jazzy's tf2_msgs defines it (same name, same definition, so the same
# type hash: readers of the real package match it). PyPI has no ros-jazzy-tf2-msgs wheel; /tf needs the type.
cmake_minimum_required(VERSION 3.8)
project(tf2_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TFMessage.msg"
  DEPENDENCIES geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
