# The evovox command: the only place that wires the modules together.
add_executable(evovox main.cpp modes_command.cpp)
target_link_libraries(evovox PRIVATE evovox::materials evovox::fem CLI11::CLI11 nlohmann_json::nlohmann_json
                                     evovox_warnings)
