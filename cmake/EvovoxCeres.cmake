# Ceres for the targets that need it (the gradient engine, calibration), as evovox::ceres.
#
# Debian's CMake package points at the static libceres.a and adds ATLAS's BLAS to every link
# (libf77blas, libatlas): in our executables that BLAS then came first and replaced the
# OpenBLAS that CHOLMOD is set up to use, and the Eigen code compiled into the archive without
# AVX mixed with ours. The shared library keeps Ceres' own dependencies behind its own DT_NEEDED
# entries, after CHOLMOD's, so the BLAS of the whole program stays OpenBLAS.
find_package(Ceres REQUIRED)
find_library(EVOVOX_CERES_SHARED NAMES libceres.so.3 libceres.so ceres REQUIRED)
add_library(evovox_ceres INTERFACE)
add_library(evovox::ceres ALIAS evovox_ceres)
target_include_directories(evovox_ceres SYSTEM INTERFACE $<TARGET_PROPERTY:Ceres::ceres,INTERFACE_INCLUDE_DIRECTORIES>)
target_link_libraries(evovox_ceres INTERFACE ${EVOVOX_CERES_SHARED} glog::glog Eigen3::Eigen)
