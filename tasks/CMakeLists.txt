# Tasks: each over the core and one domain library. A new task is a folder here plus one line.
add_subdirectory(resonance)
add_subdirectory(locomotion)
add_subdirectory(cage)
add_subdirectory(electro)
