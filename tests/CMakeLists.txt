find_package(GTest REQUIRED)
include(GoogleTest)

function(evovox_test name)
  add_executable(${name} ${name}.cpp ${ARGN})
  target_link_libraries(${name} PRIVATE evovox::robotics_ext evovox::geometry evovox::optimize evovox::cppn evovox::fem evovox::materials GTest::gtest GTest::gtest_main
                                        nlohmann_json::nlohmann_json evovox_warnings)
  target_compile_definitions(${name} PRIVATE
    EVOVOX_CLI_PATH="$<TARGET_FILE:evovox>"
    EVOVOX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

evovox_test(test_materials)
evovox_test(test_elements)
evovox_test(test_modal)
evovox_test(test_calculix)
evovox_test(test_cholesky)
evovox_test(test_cppn)
evovox_test(test_neat)
evovox_test(test_resonance)
evovox_test(test_statistics)
evovox_test(test_geometry)
evovox_test(test_vxa)
evovox_test(test_softbody)
evovox_test(test_cli)
add_dependencies(test_cli evovox)
