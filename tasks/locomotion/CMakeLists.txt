# evovox::locomotion: chapter 2's walking soft robots (distance travelled by the centre of
# mass), over the core and the soft-body simulator.
add_library(evovox_locomotion locomotion_task.cpp ensemble.cpp step_check.cpp step_convergence.cpp)
add_library(evovox::locomotion ALIAS evovox_locomotion)
target_include_directories(evovox_locomotion PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(evovox_locomotion
  PUBLIC evovox::core evovox::softbody evovox::materials
  PRIVATE evovox_warnings)
