# evovox::materials: materials, material libraries and voxel layouts. Uses no other evovox module.

# The shipped libraries are compiled in, so the program needs no data directory at run time.
file(GLOB _library_files CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/data/materials/*.json")
list(SORT _library_files)
set(_entries "")
foreach(_file IN LISTS _library_files)
  get_filename_component(_name "${_file}" NAME_WE)
  file(READ "${_file}" _text)
  string(APPEND _entries "    {\"${_name}\", R\"evovox_json(${_text})evovox_json\"},\n")
endforeach()
configure_file(builtin_libraries.cpp.in "${CMAKE_CURRENT_BINARY_DIR}/builtin_libraries.cpp" @ONLY)

add_library(evovox_materials
  atomic_file.cpp
  closed_loop_control.cpp
  grading.cpp
  json_input.cpp
  material_library.cpp
  text_table.cpp
  voxel_layout.cpp
  vxa.cpp
  "${CMAKE_CURRENT_BINARY_DIR}/builtin_libraries.cpp")
add_library(evovox::materials ALIAS evovox_materials)
target_include_directories(evovox_materials PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include"
                                            PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
find_package(pugixml REQUIRED)
target_link_libraries(evovox_materials PRIVATE nlohmann_json::nlohmann_json pugixml::pugixml evovox_warnings)
