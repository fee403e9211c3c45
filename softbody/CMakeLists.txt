# evovox::softbody: the voxel soft-body simulator (beams between voxel point masses, floor,
# friction, thermal actuation) and robots built from layouts. Knows nothing of optimization.
add_library(evovox_softbody robot.cpp soft_body.cpp soft_body_collision.cpp soft_body_forces.cpp soft_body_integration.cpp
                            soft_body_voxelyze.cpp vxa_physics.cpp)
add_library(evovox::softbody ALIAS evovox_softbody)
target_include_directories(evovox_softbody PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(evovox_softbody
  PUBLIC evovox::materials
  PRIVATE evovox_warnings)
