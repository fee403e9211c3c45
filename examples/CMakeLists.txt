# Every example runs as a test, so the documentation never rots.
foreach(example ex1_cantilever_modes ex2_mesh_convergence ex3_tune_small_beam)
  add_executable(${example} ${example}.cpp)
  target_link_libraries(${example} PRIVATE evovox::optimize evovox::cppn evovox::fem evovox::materials evovox_warnings)
  add_test(NAME example.${example} COMMAND ${example})
endforeach()
