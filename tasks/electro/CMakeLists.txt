# evovox::electro: chapter 4's electrophysiological robots (conductive tissue, a pacemaker or
# touch sensors, muscles that fire), over the core and the soft-body simulator.
add_library(evovox_electro electro_task.cpp)
add_library(evovox::electro ALIAS evovox_electro)
target_include_directories(evovox_electro PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(evovox_electro
  PUBLIC evovox::core evovox::softbody evovox::materials
  PRIVATE evovox_warnings)
