# evovox::cluster: the processes of one job (a single process, or MPI ranks under mpirun / srun)
# and how they share work. Open MPI stays inside this library; without it (EVOVOX_MPI off or
# not found) every process is a job of one.
add_library(evovox_cluster job.cpp run_queue.cpp worker_channel.cpp)
add_library(evovox::cluster ALIAS evovox_cluster)
target_include_directories(evovox_cluster PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(evovox_cluster PRIVATE Threads::Threads evovox_warnings)
if(EVOVOX_WITH_MPI)
  target_link_libraries(evovox_cluster PRIVATE MPI::MPI_CXX)
  target_compile_definitions(evovox_cluster PRIVATE EVOVOX_WITH_MPI)
endif()
