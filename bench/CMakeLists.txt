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
