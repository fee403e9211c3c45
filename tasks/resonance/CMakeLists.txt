# evovox::resonance: chapter 7's resonance tuning (frequencies of a layout against targets),
# over the core and the FEM library; material calibration from measured frequencies and modal
# parameters from a measured frequency response, and the pairing of measured modes with the
# model's by their shapes (Ceres, private to this target).
add_library(evovox_resonance calibration.cpp frequency_objective.cpp measured_frf.cpp modal_fit.cpp mode_correlation.cpp
                             relaxation.cpp resonance_task.cpp shape_calibration.cpp)
add_library(evovox::resonance ALIAS evovox_resonance)
target_include_directories(evovox_resonance PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(evovox_resonance
  PUBLIC evovox::core evovox::fem evovox::materials
  PRIVATE evovox::ceres evovox_warnings)
