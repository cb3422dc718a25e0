# tests: C tests (test_*.c), CLI tests (cli_*.sh), soak and browser drivers.
#
# Every tests/test_*.c is one executable and one CTest test; every
# tests/cli_*.sh is a shell test run with the built shearcast binary.
# Exit status 77 means "skipped" (a data package is missing outside CI).
file(GLOB SC_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.c)
file(GLOB SC_TEST_SUPPORT CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.c)
if(SC_TEST_SUPPORT)
  add_library(sc_testsupport STATIC ${SC_TEST_SUPPORT})
  target_link_libraries(sc_testsupport PUBLIC shearcast)
  target_include_directories(sc_testsupport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support
                             ${PROJECT_SOURCE_DIR}/src)
endif()
foreach(src ${SC_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_compile_options(${name} PRIVATE ${SC_WARNINGS})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src ${NIFTI_INCLUDE_DIR} ${TEEM_INCLUDE_DIR})
  if(SC_TEST_SUPPORT)
    target_link_libraries(${name} PRIVATE sc_testsupport)
  else()
    target_link_libraries(${name} PRIVATE shearcast)
  endif()
  if(name MATCHES "^test_server" OR name STREQUAL "test_alloc" OR name STREQUAL "test_flow"
     OR name STREQUAL "test_slice")
    target_link_libraries(${name} PRIVATE shearcast_server shearcast_client)
  endif()
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77
    ENVIRONMENT "SC_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/tmp;SC_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endforeach()

file(GLOB SC_CLI_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli_*.sh)
foreach(script ${SC_CLI_TESTS})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME ${name} COMMAND bash ${script} $<TARGET_FILE:shearcast-cli>)
  set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77
    ENVIRONMENT "SC_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/tmp/${name};SC_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endforeach()

# The browser client's end-to-end tests (tests/browser): chromium against a
# real shearcast serve; screenshots under the build folder's browser-artifacts/.
# client.test.mjs, then editor.test.mjs (the editor, the Options labels, the
# page's smaller fixes, axe-core), each with its own server and browser.
# Without node the test skips (77), or fails under CI.
add_test(NAME browser_client COMMAND sh -c
  "command -v node >/dev/null || { echo 'node missing'; [ -n \"$CI\" ] && exit 1; exit 77; }; node \"$0\" \"$2\" && exec node \"$1\" \"$2\""
  ${CMAKE_CURRENT_SOURCE_DIR}/browser/client.test.mjs ${CMAKE_CURRENT_SOURCE_DIR}/browser/editor.test.mjs
  $<TARGET_FILE:shearcast-cli>)
set_tests_properties(browser_client PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)

# The patient's orientation in the page (issue 13): letters, named views
# against `shearcast render --view NAME`, the linked slice views against
# `shearcast slice`, axe-core with the slices shown.  About 30 s.
add_test(NAME browser_anatomy COMMAND sh -c
  "command -v node >/dev/null || { echo 'node missing'; [ -n \"$CI\" ] && exit 1; exit 77; }; exec node \"$0\" \"$1\""
  ${CMAKE_CURRENT_SOURCE_DIR}/browser/anatomy.test.mjs $<TARGET_FILE:shearcast-cli>)
set_tests_properties(browser_anatomy PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

# Looking inside in the page (issue 13): the crop sliders and clip planes
# (picture, region.crop / region.clip, the Options panel's same text, reset
# byte for byte), the region's outline on the slices, label names under
# the pointer (probe), per-label visibility, axe-core.  About 40 s.
add_test(NAME browser_region COMMAND sh -c
  "command -v node >/dev/null || { echo 'node missing'; [ -n \"$CI\" ] && exit 1; exit 77; }; exec node \"$0\" \"$1\""
  ${CMAKE_CURRENT_SOURCE_DIR}/browser/region.test.mjs $<TARGET_FILE:shearcast-cli>)
set_tests_properties(browser_region PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

# Dragging in the page through a slow link (tests/support/slowlink.py: 180
# kB/s, 280 ms, small buffers; issue 15): the still within 4 s of the last
# change, at most 3 stale frames after it, 3 frames a second while dragging.
# About 25 s; alone (RUN_SERIAL), since it measures time.
add_test(NAME browser_slowlink COMMAND sh -c
  "command -v node >/dev/null || { echo 'node missing'; [ -n \"$CI\" ] && exit 1; exit 77; }; exec node \"$0\" \"$1\" --assert"
  ${CMAKE_CURRENT_SOURCE_DIR}/browser/slowlink.mjs $<TARGET_FILE:shearcast-cli>)
set_tests_properties(browser_slowlink PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 180 RUN_SERIAL TRUE)

# tests/mpi_views.c: several views in one MPI job (the mpi-columns engine's
# re-tiling between frames); cli_mpi.sh runs it under mpirun.
add_executable(mpi_views mpi_views.c)
target_compile_options(mpi_views PRIVATE ${SC_WARNINGS})
target_link_libraries(mpi_views PRIVATE shearcast)

# tests/soak/*.c: the soak driver soak_client (many clients, disconnects,
# readers that never read, RSS and latency of the server); cli_soak.sh runs
# it against a real shearcast serve.  It compares latencies with a baseline
# taken in the same run: alone (RUN_SERIAL), so ctest -j does not start
# another test in the middle of it.  About 30 s in Release, 60 s under ASan.
file(GLOB SC_SOAK_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/soak/*.c)
add_executable(soak_client ${SC_SOAK_SOURCES})
target_compile_options(soak_client PRIVATE ${SC_WARNINGS})
target_link_libraries(soak_client PRIVATE shearcast_client shearcast)
set_tests_properties(cli_soak PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)

# The code's shape (issue 11): no source file over 1200 lines, no function
# over 200 lines (scripts/check-shape says which).
add_test(NAME code_shape COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check-shape)

# The installed package (issue 14, cmake/package.cmake): libshearcast.so
# exports only the public API; an install into a temporary prefix has
# everything (headers, .pc, CMake package, command, web client, man page);
add_test(NAME package_symbols COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package_symbols.sh
  $<TARGET_FILE:shearcast_shared> ${PROJECT_SOURCE_DIR} $<TARGET_FILE:shearcast>
  $<TARGET_FILE:shearcast_server> $<TARGET_FILE:shearcast_client>)
add_test(NAME package_install COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package_install.sh
  ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
# examples/render.c built against that prefix with pkg-config and with
# find_package, its PNG the same bytes as shearcast render's.
# The Python module imported from that prefix renders the command's pixels.
if(NOT SC_PYTHON)
  set(SC_PYTHON python-module-not-built)
endif()
add_test(NAME package_example COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package_example.sh
  ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR} "$<$<CONFIG:Asan>:-fsanitize=address,undefined>"
  "${SC_PYTHON}")
# The Python module from the build tree against the command (python/,
# tests/python/test_module.py).
add_test(NAME python_module COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/python_module.sh
  ${SC_PYTHON} "${SC_PYTHON_DIR}" $<TARGET_FILE:shearcast-cli> $<$<CONFIG:Asan>:asan>)
foreach(t package_symbols package_install package_example python_module)
  set_tests_properties(${t} PROPERTIES SKIP_RETURN_CODE 77
    ENVIRONMENT "SC_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/tmp/${t};SC_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endforeach()
