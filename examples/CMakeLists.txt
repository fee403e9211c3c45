# Every example runs as a test, so the documentation never rots.
foreach(example ex1_cantilever_modes ex2_mesh_convergence ex3_tune_small_beam)
  add_executable(${example} ${example}.cpp)
  target_link_libraries(${example} PRIVATE evovox::resonance evovox::engines evovox_warnings)
  add_test(NAME example.${example} COMMAND ${example})
endforeach()

# Example 4 reads the shipped part and writes its exports into the build tree.
add_executable(ex4_blade_envelope ex4_blade_envelope.cpp)
target_link_libraries(ex4_blade_envelope PRIVATE evovox::geometry evovox::resonance evovox::engines
                                                 evovox_warnings)
target_compile_definitions(ex4_blade_envelope PRIVATE EVOVOX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_test(NAME example.ex4_blade_envelope COMMAND ex4_blade_envelope "${CMAKE_CURRENT_BINARY_DIR}/ex4-output")

# Example 5: a walking soft robot (the simulator, the locomotion task, CPPN-NEAT).
add_executable(ex5_walking_robot ex5_walking_robot.cpp)
target_link_libraries(ex5_walking_robot PRIVATE evovox::locomotion evovox::engines evovox_warnings)
add_test(NAME example.ex5_walking_robot COMMAND ex5_walking_robot)

# Example 6: a new task written against the core alone, evolved by CPPN-NEAT.
add_executable(ex6_new_task ex6_new_task.cpp)
target_link_libraries(ex6_new_task PRIVATE evovox::engines evovox_warnings)
add_test(NAME example.ex6_new_task COMMAND ex6_new_task)

# Example 7: gradient frequency design and material calibration.
add_executable(ex7_gradient_design ex7_gradient_design.cpp)
target_link_libraries(ex7_gradient_design PRIVATE evovox::resonance evovox::gradient evovox_warnings)
add_test(NAME example.ex7_gradient_design COMMAND ex7_gradient_design)

# Example 8: the NEAT engine on XOR, against the NEAT paper's figures.
add_executable(ex8_neat_xor ex8_neat_xor.cpp)
target_link_libraries(ex8_neat_xor PRIVATE evovox::engines evovox_warnings)
# The test runs the paper's larger-population link rate, under which every one of 100 runs solved
# (docs/validation.md), the slowest in 68 of the 300 generations allowed.
add_test(NAME example.ex8_neat_xor COMMAND ex8_neat_xor 20 paper-large)

# Example 9: a part on a shaker: effective masses and the transmissibility under base excitation.
add_executable(ex9_shaker_test ex9_shaker_test.cpp)
target_link_libraries(ex9_shaker_test PRIVATE evovox::fem evovox_warnings)
add_test(NAME example.ex9_shaker_test COMMAND ex9_shaker_test)

# Example 10: a hammer test (the receptance to a point force) and calibration from its peaks.
add_executable(ex10_hammer_test ex10_hammer_test.cpp)
target_link_libraries(ex10_hammer_test PRIVATE evovox::resonance evovox_warnings)
add_test(NAME example.ex10_hammer_test COMMAND ex10_hammer_test)

# Example 11: a roving accelerometer, the modes paired with the model's by their shapes.
add_executable(ex11_roving_accelerometer ex11_roving_accelerometer.cpp)
target_link_libraries(ex11_roving_accelerometer PRIVATE evovox::resonance evovox_warnings)
add_test(NAME example.ex11_roving_accelerometer COMMAND ex11_roving_accelerometer)

# Example 12: the highest first frequency within a stiff-material budget, against hand-drawn layouts.
add_executable(ex12_highest_first_frequency ex12_highest_first_frequency.cpp)
target_link_libraries(ex12_highest_first_frequency PRIVATE evovox::resonance evovox::gradient evovox_warnings)
add_test(NAME example.ex12_highest_first_frequency COMMAND ex12_highest_first_frequency)
