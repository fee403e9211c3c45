find_package(GTest REQUIRED)
include(GoogleTest)

# Shared fixtures (random layouts, material libraries, temporary directories): only the
# materials library, so linking them never widens what a test may reach.
add_library(evovox_test_support STATIC support/cli.cpp support/errors.cpp support/files.cpp support/layouts.cpp)
target_include_directories(evovox_test_support PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(evovox_test_support PUBLIC evovox::materials GTest::gtest PRIVATE evovox_warnings)
target_compile_definitions(evovox_test_support PRIVATE EVOVOX_CLI_PATH="$<TARGET_FILE:evovox>")

# The tests' scratch directories have fixed names under the temporary directory; each build
# gets one of its own, so that two builds' suites (a sanitizer build's beside the normal one)
# running at once do not remove or overwrite each other's files. EVOVOX_TEST_TMPDIR tells
# TestScratch.IsTheBuildsOwnUnderCtest what to expect.
set(EVOVOX_TEST_TMPDIR "${CMAKE_CURRENT_BINARY_DIR}/tmp")
file(MAKE_DIRECTORY "${EVOVOX_TEST_TMPDIR}")

# evovox_test(NAME TARGET...): a GoogleTest program that links the fixtures and exactly the
# libraries it tests, so the build refuses a test that reaches past its layer.
function(evovox_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN} evovox_test_support GTest::gtest GTest::gtest_main evovox_warnings)
  target_compile_definitions(${name} PRIVATE
    EVOVOX_CLI_PATH="$<TARGET_FILE:evovox>"
    EVOVOX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 ENVIRONMENT "TMPDIR=${EVOVOX_TEST_TMPDIR}"
                       ENVIRONMENT_MODIFICATION "EVOVOX_TEST_TMPDIR=set:${EVOVOX_TEST_TMPDIR}")
endfunction()

evovox_test(test_materials evovox::materials nlohmann_json::nlohmann_json)
evovox_test(test_vxa evovox::materials)
evovox_test(test_elements evovox::fem)
evovox_test(test_modal evovox::fem)
evovox_test(test_calculix evovox::fem)
evovox_test(test_sensitivity evovox::fem)
evovox_test(test_modal_participation evovox::fem)
evovox_test(test_base_excitation evovox::fem)
evovox_test(test_forced_response evovox::fem)
evovox_test(test_cholesky evovox::fem)
evovox_test(test_cppn evovox::cppn)
evovox_test(test_geometry evovox::geometry evovox::fem)
evovox_test(test_printer_slices evovox::geometry nlohmann_json::nlohmann_json)
evovox_test(test_statistics evovox::core)
evovox_test(test_evaluation evovox::core)
evovox_test(test_neat evovox::engines)
evovox_test(test_resonance evovox::resonance evovox::engines)
evovox_test(test_modal_fit evovox::resonance evovox::fem)
evovox_test(test_mode_correlation evovox::resonance evovox::fem)
evovox_test(test_softbody evovox::softbody evovox::locomotion evovox::engines Eigen3::Eigen)
evovox_test(test_voxelyze_reference evovox::softbody)
evovox_test(test_cage evovox::cage evovox::softbody)
evovox_test(test_electro evovox::electro evovox::softbody evovox::cppn)
evovox_test(test_es evovox::engines evovox::locomotion evovox::runs)
evovox_test(test_closed_loop evovox::engines evovox::locomotion evovox::runs evovox::softbody)
evovox_test(test_softbody_continuum evovox::softbody evovox::fem)
evovox_test(test_gradient evovox::gradient evovox::resonance)
evovox_test(test_runs evovox::runs)
evovox_test(test_cluster evovox::cluster)
if(EVOVOX_WITH_MPI)
  # Runs across 2 and 3 ranks against one process, and a killed rank (bounded by a timeout).
  add_test(NAME mpi.runs_across_ranks COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/mpi/runs_across_ranks.sh"
                                              "$<TARGET_FILE:evovox>")
  set_tests_properties(mpi.runs_across_ranks PROPERTIES TIMEOUT 300)
endif()
evovox_test(test_interactive evovox::interactive evovox::cppn nlohmann_json::nlohmann_json)
evovox_test(test_serve evovox::serve evovox::core nlohmann_json::nlohmann_json)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TEST_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
target_link_libraries(test_serve PRIVATE PkgConfig::TEST_HTTPLIB)
# The run viewer and interactive evolution in headless Chromium (Debian's), driven by
# playwright-core from the build's npm install: `evovox serve`, the pages, a simulated person.
find_program(CHROMIUM_EXECUTABLE chromium REQUIRED)
find_program(NODE_EXECUTABLE node REQUIRED)
add_test(NAME web.viewer COMMAND ${NODE_EXECUTABLE} --test "${CMAKE_CURRENT_SOURCE_DIR}/web/viewer.test.mjs")
add_test(NAME web.interactive COMMAND ${NODE_EXECUTABLE} --test "${CMAKE_CURRENT_SOURCE_DIR}/web/interactive.test.mjs")
set_tests_properties(web.viewer web.interactive PROPERTIES TIMEOUT 300 ENVIRONMENT
  "EVOVOX=$<TARGET_FILE:evovox>;PLAYWRIGHT=${EVOVOX_NPM_DIR}/node_modules/playwright-core/index.mjs;CHROMIUM=${CHROMIUM_EXECUTABLE}")
evovox_test(test_cli nlohmann_json::nlohmann_json)
add_dependencies(test_cli evovox)
# Inputs that once broke the program (tests/fuzz-cases/README.md), and the classes they stand for.
evovox_test(test_hardening nlohmann_json::nlohmann_json)
add_dependencies(test_hardening evovox)

# The mutation fuzzer (scripts/fuzz.py) over its checked-in corpus, a few fixed mutants of each
# input kind against the normal build: every one must be accepted or refused with exit 2 naming
# the file. The full runs (thousands of mutants, sanitizer build) are in docs/hardening.md.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME FuzzCorpus.FixedMutantsAreRefusedCleanly
         COMMAND ${Python3_EXECUTABLE} "${PROJECT_SOURCE_DIR}/scripts/fuzz.py" --binary "$<TARGET_FILE:evovox>"
                 --count 10 --seed 7 --jobs 1 --timeout 120 --out "${CMAKE_CURRENT_BINARY_DIR}/fuzz-findings")
set_tests_properties(FuzzCorpus.FixedMutantsAreRefusedCleanly PROPERTIES TIMEOUT 600)

# The step sweep of docs/soft-robots.md on its most regular robot (seed 5 of the evidence, 0.5 %
# on halving the corrected model's default step): the script exits 0 only when the tolerance is
# met, and its CSV holds both steps.
add_test(NAME TimestepSweep.RegularGaitMeetsTwoPercent
         COMMAND ${Python3_EXECUTABLE} "${PROJECT_SOURCE_DIR}/scripts/timestep_convergence.py"
                 "${PROJECT_SOURCE_DIR}/docs/evidence/robots/voxelyze-mid-frame/best-seed-5.vxa" --physics voxelyze-corrected
                 --fractions 0.225 --tolerance 0.02 --evovox "$<TARGET_FILE:evovox>"
                 --csv "${CMAKE_CURRENT_BINARY_DIR}/timestep-sweep.csv")
add_test(NAME TimestepSweep.SaysWhenNoStepMeetsTheTolerance
         COMMAND ${Python3_EXECUTABLE} "${PROJECT_SOURCE_DIR}/scripts/timestep_convergence.py"
                 "${PROJECT_SOURCE_DIR}/docs/evidence/robots/voxelyze-mid-frame/best-seed-5.vxa" --physics voxelyze-corrected
                 --fractions 0.225 --tolerance 0.0001 --evovox "$<TARGET_FILE:evovox>")
set_tests_properties(TimestepSweep.SaysWhenNoStepMeetsTheTolerance PROPERTIES
  PASS_REGULAR_EXPRESSION "no fraction keeps every robot under 0.01 % on halving")
# The per-robot search (simulate --converge) through the same script: seed 5 has a step at the
# corrected model's default, seed 2 (it tips) none within two halvings; the script says which.
add_test(NAME TimestepSearch.TellsRobotsWithAStepFromThoseWithout
         COMMAND ${Python3_EXECUTABLE} "${PROJECT_SOURCE_DIR}/scripts/timestep_convergence.py"
                 "${PROJECT_SOURCE_DIR}/docs/evidence/robots/voxelyze-mid-frame/best-seed-5.vxa"
                 "${PROJECT_SOURCE_DIR}/docs/evidence/robots/voxelyze-mid-frame/best-seed-2.vxa" --physics voxelyze-corrected
                 --fraction 0.225 --search --evovox "$<TARGET_FILE:evovox>" -- --max-halvings 2)
set_tests_properties(TimestepSearch.TellsRobotsWithAStepFromThoseWithout PROPERTIES
  PASS_REGULAR_EXPRESSION "no step found for 1 of 2 robots: [^\n]*best-seed-2.vxa")

# docs/architecture.md's edge list against the links the build was configured with
# (cmake/Layers.cmake writes them), so the page cannot fall behind a CMakeLists.txt.
add_test(NAME Architecture.DocumentedEdgesAreTheBuilds
         COMMAND ${Python3_EXECUTABLE} "${CMAKE_CURRENT_SOURCE_DIR}/architecture_doc.py"
                 "${PROJECT_BINARY_DIR}/architecture-links.txt" "${PROJECT_SOURCE_DIR}/docs/architecture.md")
