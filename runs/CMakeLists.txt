# evovox::runs: the settings of each kind of run (validated once, one serializer for
# config.json, --config and resume), the problems they describe, and the rebuilding of a run's
# task from its config.json (what a worker process needs). Above the tasks, below the command.
add_library(evovox_runs clamp_spec.cpp distributed_evaluation.cpp nearest_names.cpp neat_selection.cpp robot_settings.cpp run_directory.cpp settings_table.cpp task_from_config.cpp
  tune_settings.cpp)
add_library(evovox::runs ALIAS evovox_runs)
target_include_directories(evovox_runs PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(evovox_runs
  PUBLIC evovox::resonance evovox::locomotion evovox::cage evovox::electro evovox::engines evovox::gradient evovox::core evovox::fem evovox::materials
         evovox::cluster
         nlohmann_json::nlohmann_json
  PRIVATE evovox::geometry CLI11::CLI11 evovox_warnings)
