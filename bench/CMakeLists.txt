# The benchmark program (bench/README.md): every bench/*.c, by concern
# (main, options, config, cases, sweep, anchors, goals, mpi, run, stats,
# report, child), is the static library shearcast_bench; its one entry,
# bench_main (bench.h), is what `shearcast bench` calls.  A library rather
# than an executable of its own: `mpirun -n N shearcast bench --mpi` must
# stay one process per rank that initialises MPI in the CLI's main, and the
# tests and docs run `build/shearcast bench`.
#
# Its data, goals.json (the goals and the paths), is read at every run:
# from $SC_SOURCE_DIR/bench, else from this source tree
# (SC_BENCH_SOURCE_DIR), else from the copy made here in the build tree
# (build/bench/goals.json, next to volpack_anchor).
file(GLOB SC_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_library(shearcast_bench STATIC ${SC_BENCH_SOURCES})
target_include_directories(shearcast_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(shearcast_bench PRIVATE ${SC_WARNINGS})
target_compile_definitions(shearcast_bench PRIVATE
  SC_BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(shearcast_bench PUBLIC shearcast)
configure_file(goals.json ${CMAKE_CURRENT_BINARY_DIR}/goals.json COPYONLY)

# Benchmark anchors (issue 3, bench/anchors/README.md): the renderers users
# would pick instead of shearcast, built only when their packages are present.
#
#   volpack_anchor  VolPack's classified run-length-encoded shear-warp
#                   (Debian libvolpack1-dev); built when volpack.h and
#                   libvolpack are found, skipped silently otherwise.
#   vtk_anchor.py   VTK's vtkFixedPointVolumeRayCastMapper, a Python script
#                   run with Debian's /usr/bin/python3 (python3-vtk9); not
#                   built, nothing to do here.
#
# VolPack's 1994 header (K&R-era macros) is not held to the project's
# warning set: the anchor gets its own flags and never -Werror.

find_path(VOLPACK_INCLUDE_DIR volpack.h)
find_library(VOLPACK_LIBRARY volpack)

if(VOLPACK_INCLUDE_DIR AND VOLPACK_LIBRARY)
  add_executable(volpack_anchor ${CMAKE_CURRENT_SOURCE_DIR}/anchors/volpack_anchor.c)
  target_include_directories(volpack_anchor PRIVATE ${VOLPACK_INCLUDE_DIR})
  target_compile_options(volpack_anchor PRIVATE -Wall -Wno-unused-parameter)
  target_link_libraries(volpack_anchor PRIVATE shearcast ${VOLPACK_LIBRARY} m)
  message(STATUS "bench: volpack_anchor enabled (${VOLPACK_LIBRARY})")
else()
  message(STATUS "bench: VolPack not found (libvolpack1-dev); volpack_anchor not built")
endif()
