# evovox::cppn: CPPN genomes, activation functions, compiled network evaluation, decoders.
add_library(evovox_cppn activation.cpp control_decoder.cpp decoder.cpp genome.cpp genome_io.cpp inputs.cpp network.cpp)
add_library(evovox::cppn ALIAS evovox_cppn)
target_include_directories(evovox_cppn PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(evovox_cppn PUBLIC evovox::materials Eigen3::Eigen nlohmann_json::nlohmann_json
                                  PRIVATE evovox_warnings)
