# evovox::softbody: the voxel soft-body simulator (beams between voxel point masses, floor,
# friction, thermal actuation) and robots built from layouts. Knows nothing of optimization.
add_library(evovox_softbody robot.cpp soft_body.cpp soft_body_collision.cpp soft_body_forces.cpp soft_body_integration.cpp
                            soft_body_voxelyze.cpp vxa_physics.cpp electrophysiology.cpp
                            muscle_networks.cpp frame_recording.cpp)
add_library(evovox::softbody ALIAS evovox_softbody)
target_include_directories(evovox_softbody PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(evovox_softbody
  PUBLIC evovox::materials
  PRIVATE evovox_warnings)
# The simulator never reads errno: without it sqrt is one instruction instead of a call guarded
# by a branch (measured in bench_softbody, docs/performance.md).
target_compile_options(evovox_softbody PRIVATE -fno-math-errno)
# The Voxelyze link loop is written for `#pragma omp simd` (vectorisation only, no threads).
set_source_files_properties(soft_body_voxelyze.cpp PROPERTIES COMPILE_OPTIONS "-fopenmp-simd")
