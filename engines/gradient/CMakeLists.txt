# evovox::gradient: gradient-based design over the core's DifferentiableTask: density filter,
# Heaviside projection with continuation, NLopt (MMA, CCSAQ, SLSQP) or Ceres least squares for
# the continuous steps, then a discrete polish through the batch evaluator. An engine: it
# never links a finite element or a simulator. NLopt and Ceres stay private to it.
add_library(evovox_gradient continuous_step.cpp design_filter.cpp gradient_design.cpp projection.cpp)
add_library(evovox::gradient ALIAS evovox_gradient)
target_include_directories(evovox_gradient PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(evovox_gradient
  PUBLIC evovox::core evovox::materials nlohmann_json::nlohmann_json
  PRIVATE NLopt::nlopt evovox::ceres evovox_warnings)
