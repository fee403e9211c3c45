# evovox::interactive: chapter 8's interactive evolution. A person is the evaluator
# (PreferenceEvaluator, a core::BatchEvaluator); CPPN-NEAT (engines) breeds the designs; the
# session lives on disk. No solver, simulator or task.
add_library(evovox_interactive preference_evaluator.cpp session.cpp)
add_library(evovox::interactive ALIAS evovox_interactive)
target_include_directories(evovox_interactive PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(evovox_interactive PUBLIC evovox::core evovox::materials nlohmann_json::nlohmann_json
                                         PRIVATE evovox::engines evovox::cppn evovox_warnings Threads::Threads)
