# evovox::optimize: the Task interface, the NEAT engine, parallel cached evaluation, the
# resonance-tuning task and run bookkeeping.
add_library(evovox_optimize cppn_evolution.cpp direct_evolution.cpp evaluation_pool.cpp evolution.cpp neat.cpp resonance_task.cpp statistics.cpp)
add_library(evovox::optimize ALIAS evovox_optimize)
target_include_directories(evovox_optimize PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(evovox_optimize
  PUBLIC evovox::fem evovox::cppn evovox::materials nlohmann_json::nlohmann_json
  PRIVATE evovox_warnings Threads::Threads)
