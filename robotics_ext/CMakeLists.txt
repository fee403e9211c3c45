# evovox::robotics_ext: the voxel soft-body simulator and the soft-robot tasks, evaluated by the
# engines of evovox::optimize through its Task interface.
add_library(evovox_robotics_ext locomotion.cpp robot.cpp soft_body.cpp)
add_library(evovox::robotics_ext ALIAS evovox_robotics_ext)
target_include_directories(evovox_robotics_ext PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(evovox_robotics_ext
  PUBLIC evovox::optimize evovox::materials
  PRIVATE evovox_warnings)
