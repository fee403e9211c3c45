find_package(benchmark REQUIRED)
add_executable(bench_modal bench_modal.cpp)
target_link_libraries(bench_modal PRIVATE evovox::fem evovox::materials benchmark::benchmark evovox_warnings)
add_executable(bench_tune bench_tune.cpp)
target_link_libraries(bench_tune PRIVATE evovox::resonance evovox::engines evovox::gradient benchmark::benchmark
                                         evovox_warnings)
add_executable(bench_softbody bench_softbody.cpp)
target_link_libraries(bench_softbody PRIVATE evovox::locomotion evovox::cage evovox::softbody benchmark::benchmark
                                             evovox_warnings)
add_executable(bench_slices bench_slices.cpp)
target_link_libraries(bench_slices PRIVATE evovox::geometry evovox::materials benchmark::benchmark evovox_warnings)
