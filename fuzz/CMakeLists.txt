# Fuzz targets (fuzz/README.md).  Every fuzz_TARGET.c defines one
# LLVMFuzzerTestOneInput:
#  - with SC_FUZZ=ON (clang; fuzz/run-short) it becomes fuzz_TARGET, linked
#    with libFuzzer, and the whole build is instrumented (ASan + UBSan);
#  - otherwise it becomes fuzz_replay_TARGET (replay.c's main) and the CTest
#    test fuzz_TARGET replays the generated seed corpus and the committed
#    crash reproducers of regressions/TARGET/ through it, in every build.
# The seed corpora are generated (make_corpus.c) into corpus/ of this build
# folder, never committed.
file(GLOB SC_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.c)

add_library(sc_fuzz_common STATIC common.c)
target_link_libraries(sc_fuzz_common PUBLIC shearcast ZLIB::ZLIB)
target_compile_options(sc_fuzz_common PRIVATE ${SC_WARNINGS})

add_executable(sc_fuzz_corpus make_corpus.c)
target_include_directories(sc_fuzz_corpus PRIVATE ${NIFTI_INCLUDE_DIR} ${TEEM_INCLUDE_DIR})
target_compile_options(sc_fuzz_corpus PRIVATE ${SC_WARNINGS})
target_link_libraries(sc_fuzz_corpus PRIVATE sc_fuzz_common shearcast)
set(SC_FUZZ_CORPUS ${CMAKE_CURRENT_BINARY_DIR}/corpus)
add_custom_command(OUTPUT ${SC_FUZZ_CORPUS}/.stamp
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${SC_FUZZ_CORPUS}
  # niftilib and teem keep a few allocations to the end: not ours to report
  COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=0
          $<TARGET_FILE:sc_fuzz_corpus> ${SC_FUZZ_CORPUS} ${PROJECT_SOURCE_DIR}
  COMMAND ${CMAKE_COMMAND} -E touch ${SC_FUZZ_CORPUS}/.stamp
  DEPENDS sc_fuzz_corpus
  COMMENT "Generating the fuzz seed corpora in ${SC_FUZZ_CORPUS}")
add_custom_target(fuzz_corpus ALL DEPENDS ${SC_FUZZ_CORPUS}/.stamp)

set(SC_FUZZ_ALL fuzz_corpus)
foreach(src ${SC_FUZZ_SOURCES})
  get_filename_component(name ${src} NAME_WE)   # fuzz_TARGET
  string(REGEX REPLACE "^fuzz_" "" target ${name})
  if(SC_FUZZ)
    set(exe ${name})
    add_executable(${exe} ${src})
    target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
  else()
    set(exe fuzz_replay_${target})
    add_executable(${exe} ${src} replay.c)
  endif()
  list(APPEND SC_FUZZ_ALL ${exe})
  target_compile_options(${exe} PRIVATE ${SC_WARNINGS})
  target_link_libraries(${exe} PRIVATE sc_fuzz_common)
  if(target STREQUAL "server")
    target_include_directories(${exe} PRIVATE ${PROJECT_SOURCE_DIR}/src)
    target_link_libraries(${exe} PRIVATE shearcast_server)
  endif()
  if(BUILD_TESTING AND NOT SC_FUZZ)
    add_test(NAME ${name} COMMAND ${exe} ${SC_FUZZ_CORPUS}/${target}
             ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${target})
    set_tests_properties(${name} PROPERTIES LABELS fuzz TIMEOUT 300)
  endif()
endforeach()
add_custom_target(fuzz_all DEPENDS ${SC_FUZZ_ALL})
