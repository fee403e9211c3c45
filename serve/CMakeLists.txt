# evovox::serve: the HTTP server (cpp-httplib) of the run viewer and of interactive evolution, and
# their browser files. Below cli/; reads run files and material libraries, drives sessions;
# links no solver or simulator.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

add_library(evovox_serve run_server.cpp)
add_library(evovox::serve ALIAS evovox_serve)
target_include_directories(evovox_serve PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(evovox_serve PUBLIC evovox::materials evovox::interactive PRIVATE evovox::core PkgConfig::CPP_HTTPLIB nlohmann_json::nlohmann_json
                                                                    evovox_warnings)

# The browser side: three.js from npm (package-lock.json pins it), installed at build time and
# copied with the viewer's own files to web/ beside the evovox program. playwright-core comes
# with it for the browser tests.
find_program(NPM_EXECUTABLE npm)
if(NOT NPM_EXECUTABLE)
  message(FATAL_ERROR "evovox serve needs npm at build time (three.js); scripts/setup.sh installs it")
endif()
set(EVOVOX_NPM_DIR "${CMAKE_BINARY_DIR}/web-npm" CACHE INTERNAL "")
file(MAKE_DIRECTORY "${EVOVOX_NPM_DIR}")
set(_web_sources index.html viewer.js viewer.css interactive.html interactive.js)
set(_web_out "${CMAKE_BINARY_DIR}/cli/web")
add_custom_command(
  OUTPUT "${EVOVOX_NPM_DIR}/node_modules/.package-lock.json"
  COMMAND ${CMAKE_COMMAND} -E make_directory "${EVOVOX_NPM_DIR}"
  COMMAND ${CMAKE_COMMAND} -E copy "${CMAKE_CURRENT_SOURCE_DIR}/web/package.json"
          "${CMAKE_CURRENT_SOURCE_DIR}/web/package-lock.json" "${EVOVOX_NPM_DIR}/"
  COMMAND ${NPM_EXECUTABLE} ci --no-audit --no-fund --loglevel=error
  WORKING_DIRECTORY "${EVOVOX_NPM_DIR}"
  DEPENDS web/package.json web/package-lock.json
  COMMENT "npm ci (three.js, webgazer, playwright-core)")
set(_web_outputs "")
foreach(_file IN LISTS _web_sources)
  add_custom_command(OUTPUT "${_web_out}/${_file}"
                     COMMAND ${CMAKE_COMMAND} -E copy "${CMAKE_CURRENT_SOURCE_DIR}/web/${_file}" "${_web_out}/${_file}"
                     DEPENDS "web/${_file}")
  list(APPEND _web_outputs "${_web_out}/${_file}")
endforeach()
add_custom_command(
  OUTPUT "${_web_out}/three/three.module.js"
  COMMAND ${CMAKE_COMMAND} -E make_directory "${_web_out}/three"
  COMMAND ${CMAKE_COMMAND} -E copy "${EVOVOX_NPM_DIR}/node_modules/three/build/three.module.js"
          "${EVOVOX_NPM_DIR}/node_modules/three/build/three.core.js"
          "${EVOVOX_NPM_DIR}/node_modules/three/examples/jsm/controls/OrbitControls.js"
          "${EVOVOX_NPM_DIR}/node_modules/three/examples/jsm/objects/MarchingCubes.js"
          "${EVOVOX_NPM_DIR}/node_modules/three/LICENSE" "${_web_out}/three/"
  DEPENDS "${EVOVOX_NPM_DIR}/node_modules/.package-lock.json")
list(APPEND _web_outputs "${_web_out}/three/three.module.js")
# webgazer (webcam gaze, chapter 8's eye tracker replaced) with its face-mesh model files, so it
# runs from this server alone.
add_custom_command(
  OUTPUT "${_web_out}/webgazer/webgazer.js"
  COMMAND ${CMAKE_COMMAND} -E make_directory "${_web_out}/webgazer"
  COMMAND ${CMAKE_COMMAND} -E copy "${EVOVOX_NPM_DIR}/node_modules/webgazer/dist/webgazer.js"
          "${EVOVOX_NPM_DIR}/node_modules/webgazer/LICENSE.md" "${_web_out}/webgazer/"
  COMMAND ${CMAKE_COMMAND} -E copy_directory "${EVOVOX_NPM_DIR}/node_modules/webgazer/dist/mediapipe"
          "${_web_out}/webgazer/mediapipe"
  DEPENDS "${EVOVOX_NPM_DIR}/node_modules/.package-lock.json")
list(APPEND _web_outputs "${_web_out}/webgazer/webgazer.js")
add_custom_target(evovox_web ALL DEPENDS ${_web_outputs})
