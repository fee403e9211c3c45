# evovox::softbody: the voxel soft-body simulator (beams between voxel point masses, floor,
# friction, thermal actuation) and robots built from layouts. Knows nothing of optimization.
add_library(evovox_softbody robot.cpp soft_body.cpp soft_body_collision.cpp soft_body_forces.cpp soft_body_integration.cpp
                            soft_body_voxelyze.cpp soft_body_voxelyze_frames.cpp vxa_physics.cpp electrophysiology.cpp
                            muscle_networks.cpp frame_recording.cpp)
add_library(evovox::softbody ALIAS evovox_softbody)
target_include_directories(evovox_softbody PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(evovox_softbody
  PUBLIC evovox::materials
  PRIVATE evovox_warnings)
# The simulator never reads errno: without it sqrt is one instruction instead of a call guarded
# by a branch (measured in bench_softbody, docs/performance.md).
target_compile_options(evovox_softbody PRIVATE -fno-math-errno)
# The Voxelyze link loops are written for `#pragma omp simd` (vectorisation only, no threads).
set_source_files_properties(soft_body_voxelyze.cpp PROPERTIES COMPILE_OPTIONS "-fopenmp-simd")
# The loop in Voxelyze's frames computes both frames and blends them; GCC speculates its
# floating-point work (if-converts the loop, then vectorises it) only when told that no
# operation traps. The simulator never reads floating-point exception flags, and the values are
# the same (bench_softbody: 2x faster with it).
set_source_files_properties(soft_body_voxelyze_frames.cpp PROPERTIES COMPILE_OPTIONS "-fopenmp-simd;-fno-trapping-math")
