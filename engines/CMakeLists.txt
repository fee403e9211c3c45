# evovox::engines: optimizers over the core's Task and batch evaluator: CPPN-NEAT and the
# direct-encoding genetic algorithm. They know genomes, layouts and fitness values; never a
# finite element or a simulator (the build enforces it: this target links neither).
add_library(evovox_engines cppn_evolution.cpp direct_evolution.cpp es_evolution.cpp neat.cpp)
add_library(evovox::engines ALIAS evovox_engines)
target_include_directories(evovox_engines PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(evovox_engines
  PUBLIC evovox::core evovox::cppn evovox::materials
  PRIVATE evovox_warnings)

# Gradient-based design (its own folder: an engine over the core, with NLopt and Ceres inside).
add_subdirectory(gradient)
