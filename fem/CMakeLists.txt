# evovox::fem: meshes from layouts, Q4/Q8/H8/H20 elements, assembly, boundary conditions and
# the modal solve (CHOLMOD factorization, Spectra Lanczos).
add_library(evovox_fem
  base_excitation.cpp
  blend.cpp
  boundary_conditions.cpp
  calculix.cpp
  element.cpp
  element_matrices.cpp
  forced_response.cpp
  mac.cpp
  memory_estimate.cpp
  mesh.cpp
  modal_damping.cpp
  modal_model.cpp
  modal_participation.cpp
  cholmod_analysis.cpp
  cholmod_factorization.cpp
  supernodal_eigen_blocks.cpp
  symmetric_block_product.cpp)
add_library(evovox::fem ALIAS evovox_fem)
target_include_directories(evovox_fem PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(evovox_fem
  PUBLIC evovox::materials Eigen3::Eigen
  PRIVATE Spectra::Spectra Cholmod::Cholmod evovox_warnings)
