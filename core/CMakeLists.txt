# evovox::core: what every engine and task shares and nothing more: the Task interface with its
# named objectives, evaluations, the batch-evaluator interface and its threaded cached pool, the
# Evolution interface with its run records, a parallel loop, and the statistics that compare runs. No FEM, no
# simulator, no genome.
add_library(evovox_core batch_evaluator.cpp differentiable_task.cpp evaluation_pool.cpp evolution.cpp objective_comparison.cpp parallel_for.cpp quantity.cpp run_files.cpp statistics.cpp task.cpp)
add_library(evovox::core ALIAS evovox_core)
target_include_directories(evovox_core PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(evovox_core
  PUBLIC evovox::materials nlohmann_json::nlohmann_json
  PRIVATE evovox_warnings Threads::Threads)
