# The Python module shearcast (issue 14; docs/library.md): shearcast/__init__.py
# over the C extension shearcast._core (_core.c), which links libshearcast.so
# and uses its public API only.  In the build tree it is build/python/shearcast
# (PYTHONPATH=build/python); `cmake --install` puts it under
# PREFIX/lib/python3/dist-packages/shearcast, Debian's layout.
#
# Debian's /usr/bin/python3 is the one wanted (numpy from python3-numpy):
# it is taken over any other python3 on the PATH unless Python3_EXECUTABLE
# is given.  Without Python's headers (python3-dev) the module is not built.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
if(NOT Python3_Development.Module_FOUND)
  message(STATUS "shearcast: no Python headers (python3-dev): the Python module is not built")
  return()
endif()
message(STATUS "shearcast: Python module for ${Python3_EXECUTABLE} (${Python3_VERSION})")

set(SC_PY_DIR ${CMAKE_CURRENT_BINARY_DIR}/shearcast)
Python3_add_library(shearcast_python MODULE WITH_SOABI shearcast/_core.c)
target_link_libraries(shearcast_python PRIVATE shearcast_shared)
target_compile_options(shearcast_python PRIVATE ${SC_WARNINGS})
set_target_properties(shearcast_python PROPERTIES
  OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${SC_PY_DIR}
  C_VISIBILITY_PRESET hidden
  # installed: PREFIX/lib/python3/dist-packages/shearcast -> PREFIX/lib
  INSTALL_RPATH "$ORIGIN/../../..")
add_custom_command(OUTPUT ${SC_PY_DIR}/__init__.py
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/shearcast/__init__.py
          ${SC_PY_DIR}/__init__.py
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/shearcast/__init__.py)
add_custom_target(shearcast_python_files ALL DEPENDS ${SC_PY_DIR}/__init__.py)
add_dependencies(shearcast_python shearcast_python_files)

set(SC_PY_INSTALL ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages/shearcast)
install(TARGETS shearcast_python LIBRARY DESTINATION ${SC_PY_INSTALL})
install(FILES shearcast/__init__.py DESTINATION ${SC_PY_INSTALL})
set(SC_PYTHON ${Python3_EXECUTABLE} PARENT_SCOPE)
set(SC_PYTHON_DIR ${CMAKE_CURRENT_BINARY_DIR} PARENT_SCOPE)
