# evovox::cage: chapter 3's soft robots reaching or squeezing out of a cage through its
# apertures, over the core and the soft-body simulator.
add_library(evovox_cage cage_task.cpp)
add_library(evovox::cage ALIAS evovox_cage)
target_include_directories(evovox_cage PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(evovox_cage
  PUBLIC evovox::core evovox::softbody evovox::materials
  PRIVATE evovox_warnings)
