# Options for `cmake --graphviz` (scripts/architecture-graph.sh, docs/architecture.md): the
# evovox libraries and the command only; tests, benchmarks, examples and external packages left
# out so that the layers stay readable.
set(GRAPHVIZ_EXTERNAL_LIBS FALSE)
set(GRAPHVIZ_GENERATE_PER_TARGET FALSE)
set(GRAPHVIZ_GENERATE_DEPENDERS FALSE)
set(GRAPHVIZ_IGNORE_TARGETS "^test_" "^bench_" "^ex[0-9]" "evovox_warnings" "evovox_ceres" "evovox_test_support" "^GTest" "^gtest" "^gmock")
