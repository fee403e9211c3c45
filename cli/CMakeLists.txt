# The evovox command: the only place that wires the modules together.
find_package(PNG REQUIRED)
add_executable(evovox main.cpp modes_command.cpp picture.cpp profile_command.cpp stats_command.cpp tune_command.cpp tune_setup.cpp)
target_link_libraries(evovox PRIVATE evovox::materials evovox::fem evovox::cppn evovox::optimize CLI11::CLI11
                                     nlohmann_json::nlohmann_json PNG::PNG evovox_warnings)
