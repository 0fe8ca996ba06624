cmake_minimum_required(VERSION 3.8)
project(vinet_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

# msg/*.msg are generated from vinet_lightning/msgs.py (tests/runtime/test_dds_types.py checks it)
rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TrackPwm.msg"
  "msg/TerrainPrediction.msg"
  DEPENDENCIES std_msgs
)

ament_package()
