# The evovox command: parsing and wiring only; settings, problems and run files live in the
# libraries below (runs, core).
add_executable(evovox calibrate_command.cpp export_command.cpp frf_request.cpp gradient_tune.cpp main.cpp modal_fit_command.cpp modes_command.cpp point_option.cpp profile_command.cpp generation_loop.cpp tune_files.cpp robot_command.cpp electro_files.cpp serve_command.cpp serve_designs.cpp run_inputs.cpp shared_run.cpp stats_command.cpp tune_command.cpp tune_options.cpp unknown_options.cpp voxelize_command.cpp)
target_link_libraries(evovox PRIVATE evovox::cluster evovox::materials evovox::fem evovox::cppn evovox::core evovox::engines evovox::gradient evovox::geometry evovox::softbody evovox::resonance evovox::locomotion evovox::electro evovox::runs evovox::serve CLI11::CLI11
                                     nlohmann_json::nlohmann_json evovox_warnings)
