# The layering of docs/architecture.md, checked when the build is configured: a target that
# reaches (directly or through another target) a library its layer must not know stops the
# configuration with the path that breaks the rule.

# All evovox targets `target` links, directly or transitively, into the variable `out`.
function(_evovox_reached target out)
  set(seen "")
  set(queue ${target})
  while(queue)
    list(POP_FRONT queue current)
    if(NOT TARGET ${current})
      continue()
    endif()
    get_target_property(aliased ${current} ALIASED_TARGET)
    if(aliased)
      set(current ${aliased})
    endif()
    get_target_property(links ${current} LINK_LIBRARIES)
    get_target_property(interface_links ${current} INTERFACE_LINK_LIBRARIES)
    foreach(link IN LISTS links interface_links)
      string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" link "${link}")
      if(link MATCHES "^evovox" AND TARGET ${link})
        get_target_property(real ${link} ALIASED_TARGET)
        if(real)
          set(link ${real})
        endif()
        if(NOT link IN_LIST seen)
          list(APPEND seen ${link})
          list(APPEND queue ${link})
        endif()
      endif()
    endforeach()
  endwhile()
  set(${out} ${seen} PARENT_SCOPE)
endfunction()

# evovox_forbid(TARGET t NOT lib...): t must not reach any of the libraries.
function(evovox_forbid)
  cmake_parse_arguments(ARG "" "TARGET" "NOT" ${ARGN})
  _evovox_reached(${ARG_TARGET} reached)
  foreach(forbidden IN LISTS ARG_NOT)
    if(forbidden IN_LIST reached)
      message(FATAL_ERROR "layering: ${ARG_TARGET} reaches ${forbidden} (docs/architecture.md); "
                          "it reaches: ${reached}")
    endif()
  endforeach()
endfunction()

function(evovox_check_layers)
  # runs/ sits above the tasks: nothing below it may reach it.
  set(tasks evovox_resonance evovox_locomotion evovox_cage evovox_electro evovox_runs evovox_interactive evovox_serve)
  set(domain_heavy evovox_fem evovox_softbody evovox_geometry)
  # Domain libraries know nothing of optimization, nor of each other beyond materials (geometry
  # draws FEM mode shapes, so it may use fem).
  foreach(domain evovox_materials evovox_fem evovox_cppn evovox_softbody evovox_geometry)
    evovox_forbid(TARGET ${domain} NOT evovox_core evovox_engines evovox_gradient ${tasks})
  endforeach()
  evovox_forbid(TARGET evovox_fem NOT evovox_softbody evovox_cppn evovox_geometry)
  evovox_forbid(TARGET evovox_softbody NOT evovox_fem evovox_cppn evovox_geometry)
  # The core: materials only.
  evovox_forbid(TARGET evovox_core NOT ${domain_heavy} evovox_cppn evovox_engines evovox_gradient ${tasks})
  # Engines: the core and genomes, never a physics library or a task.
  evovox_forbid(TARGET evovox_engines NOT ${domain_heavy} ${tasks})
  evovox_forbid(TARGET evovox_gradient NOT ${domain_heavy} evovox_cppn evovox_engines ${tasks})
  # Tasks: the core and one domain library each, no engine.
  evovox_forbid(TARGET evovox_resonance NOT evovox_softbody evovox_geometry evovox_engines evovox_gradient evovox_locomotion evovox_cage evovox_electro evovox_runs)
  evovox_forbid(TARGET evovox_locomotion NOT evovox_fem evovox_geometry evovox_engines evovox_gradient evovox_resonance evovox_cage evovox_electro evovox_runs)
  evovox_forbid(TARGET evovox_cage NOT evovox_fem evovox_geometry evovox_engines evovox_gradient evovox_resonance evovox_locomotion evovox_electro evovox_runs)
  evovox_forbid(TARGET evovox_electro NOT evovox_fem evovox_geometry evovox_engines evovox_gradient evovox_resonance evovox_locomotion evovox_cage evovox_runs)
  # Interactive evolution (chapter 8): the core, NEAT and the CPPNs; a person evaluates, so no
  # solver, simulator or task. The server over it reads run files and drives sessions.
  evovox_forbid(TARGET evovox_interactive NOT ${domain_heavy} evovox_gradient evovox_resonance evovox_locomotion
                evovox_cage evovox_electro evovox_runs evovox_serve)
  evovox_forbid(TARGET evovox_serve NOT ${domain_heavy} evovox_gradient evovox_resonance evovox_locomotion evovox_cage
                evovox_electro evovox_runs)
  # Processes (MPI): no evovox library at all, so any layer above may share work through it.
  evovox_forbid(TARGET evovox_cluster NOT evovox_materials evovox_core ${domain_heavy} evovox_cppn evovox_engines
                evovox_gradient ${tasks})
endfunction()

# TRUE in `out` if `name` is an evovox target the graph shows (not in GRAPHVIZ_IGNORE_TARGETS).
function(_evovox_in_graph name out)
  set(shown FALSE)
  if(name MATCHES "^evovox")
    set(shown TRUE)
    foreach(pattern IN LISTS GRAPHVIZ_IGNORE_TARGETS)
      if(name MATCHES "${pattern}")
        set(shown FALSE)
      endif()
    endforeach()
  endif()
  set(${out} ${shown} PARENT_SCOPE)
endfunction()

# Writes every evovox target's direct links to other evovox targets to `file`, one
# "target -> linked public|private" per line, the targets and the ignored ones as
# CMakeGraphVizOptions.cmake has them for `cmake --graphviz`. The test
# Architecture.DocumentedEdgesAreTheBuilds compares them with docs/architecture.md, so the page
# cannot fall behind a link added in a CMakeLists.txt.
function(evovox_write_links file)
  # GRAPHVIZ_IGNORE_TARGETS, which _evovox_in_graph reads (a function sees its caller's variables).
  include("${PROJECT_SOURCE_DIR}/CMakeGraphVizOptions.cmake")
  set(targets "")
  set(dirs "${PROJECT_SOURCE_DIR}")
  while(dirs)
    list(POP_FRONT dirs dir)
    get_property(here DIRECTORY "${dir}" PROPERTY BUILDSYSTEM_TARGETS)
    get_property(below DIRECTORY "${dir}" PROPERTY SUBDIRECTORIES)
    list(APPEND targets ${here})
    list(APPEND dirs ${below})
  endwhile()
  set(lines "")
  foreach(target IN LISTS targets)
    _evovox_in_graph(${target} shown)
    if(NOT shown)
      continue()
    endif()
    get_target_property(links ${target} LINK_LIBRARIES)
    get_target_property(interface_links ${target} INTERFACE_LINK_LIBRARIES)
    # A static library's private links appear in its interface as $<LINK_ONLY:...>.
    set(public "")
    foreach(link IN LISTS interface_links)
      if(NOT link MATCHES "^\\$<LINK_ONLY:")
        list(APPEND public ${link})
      endif()
    endforeach()
    foreach(link IN LISTS links interface_links)
      string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" link "${link}")
      if(NOT TARGET ${link})
        continue()
      endif()
      set(name ${link})
      get_target_property(real ${link} ALIASED_TARGET)
      if(real)
        set(name ${real})
      endif()
      _evovox_in_graph(${name} shown)
      if(NOT shown)
        continue()
      endif()
      if(link IN_LIST public)
        list(APPEND lines "${target} -> ${name} public")
      else()
        list(APPEND lines "${target} -> ${name} private")
      endif()
    endforeach()
  endforeach()
  list(REMOVE_DUPLICATES lines)
  list(SORT lines)
  list(JOIN lines "\n" text)
  file(WRITE "${file}" "${text}\n")
endfunction()
