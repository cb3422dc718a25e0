cmake_minimum_required(VERSION 3.25)
project(shearcast VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SC_WERROR "Treat warnings as errors (CI turns this on)" OFF)

# Asan: AddressSanitizer + UndefinedBehaviorSanitizer, the build the bad-input
# tests are meant to run under.
set(CMAKE_C_FLAGS_ASAN "-O1 -g -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
    CACHE STRING "C flags for the ASan+UBSan build" FORCE)
set(CMAKE_EXE_LINKER_FLAGS_ASAN "-fsanitize=address,undefined" CACHE STRING "" FORCE)
set(CMAKE_SHARED_LINKER_FLAGS_ASAN "-fsanitize=address,undefined" CACHE STRING "" FORCE)
set(CMAKE_C_FLAGS_RELEASE "-O2 -g" CACHE STRING "" FORCE)

set(SC_WARNINGS -Wall -Wextra -Wshadow -Wstrict-prototypes -Wmissing-prototypes
    -Wno-unused-parameter -Wvla -Wno-format-truncation
    -Wno-missing-field-initializers)  # {az, el, roll} leaves sc_view.pan at 0
if(SC_WERROR)
  list(APPEND SC_WARNINGS -Werror)
endif()

# SC_FUZZ: the libFuzzer build of fuzz/ (fuzz/run-short makes it in
# build-fuzz/ with clang): everything instrumented for libFuzzer's coverage
# and checked by ASan + UBSan.  Without it fuzz/ builds the replay drivers.
option(SC_FUZZ "Build the libFuzzer targets of fuzz/ (clang, see fuzz/README.md)" OFF)
if(SC_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SC_FUZZ=ON needs clang: -DCMAKE_C_COMPILER=clang")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined
                      -fno-sanitize-recover=undefined -fno-omit-frame-pointer
                      -Wno-unknown-warning-option)   # SC_WARNINGS has gcc's
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(BZip2 REQUIRED)
# Debian 12's NIFTIConfig.cmake points at /usr/lib/libznz.so.3.0.0, which the
# package installs elsewhere, and teem ships no usable imported target: find
# the libraries and headers directly.
find_path(NIFTI_INCLUDE_DIR nifti2_io.h PATH_SUFFIXES nifti REQUIRED)
find_library(NIFTI2_LIBRARY nifti2 REQUIRED)
find_library(ZNZ_LIBRARY znz REQUIRED)
find_path(TEEM_INCLUDE_DIR teem/nrrd.h REQUIRED)
find_library(TEEM_LIBRARY teem REQUIRED)
set(Teem_INCLUDE_DIRS ${TEEM_INCLUDE_DIR})
pkg_check_modules(JANSSON REQUIRED IMPORTED_TARGET jansson)
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
pkg_check_modules(LWS REQUIRED IMPORTED_TARGET libwebsockets)
# WebP stills and animations (turntables): libwebp's encoder and
# libwebpmux's WebPAnimEncoder (src/io/webp.c).
pkg_check_modules(WEBP REQUIRED IMPORTED_TARGET libwebpmux libwebp)
# DICOM through GDCM (libgdcm-dev), a C++ library: src/io/dicom.cpp is the
# one C++ source, behind a C API; CXX is enabled for it alone.
enable_language(CXX)
set(CMAKE_CXX_STANDARD 11)
find_path(GDCM_INCLUDE_DIR gdcmImageReader.h PATH_SUFFIXES gdcm-3.0 REQUIRED)
foreach(lib gdcmMSFF gdcmDSED gdcmDICT gdcmIOD gdcmCommon)
  find_library(${lib}_LIBRARY ${lib} REQUIRED)
  list(APPEND GDCM_LIBRARIES ${${lib}_LIBRARY})
endforeach()

# The rendering library: everything under src/ except the server and the
# client library, which add libwebsockets.
file(GLOB_RECURSE SC_LIB_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*.c
     ${PROJECT_SOURCE_DIR}/src/*.cpp)
list(FILTER SC_LIB_SOURCES EXCLUDE REGEX "/src/(server|client)/")
# MPI itself: added below when CMake finds MPI (src/engine/mpi_runtime.h).
list(FILTER SC_LIB_SOURCES EXCLUDE REGEX "/src/engine/(mpi_world|comm_mpi)\\.c$")
add_library(shearcast STATIC ${SC_LIB_SOURCES})
target_include_directories(shearcast
  PUBLIC ${PROJECT_SOURCE_DIR}/include
  PRIVATE ${PROJECT_SOURCE_DIR}/src ${NIFTI_INCLUDE_DIR} ${TEEM_INCLUDE_DIR}
          ${GDCM_INCLUDE_DIR})
target_compile_definitions(shearcast PUBLIC _POSIX_C_SOURCE=200809L)
# the C warnings for C; for the C++ file those that apply to C++
set(SC_CXX_WARNINGS -Wall -Wextra -Wshadow -Wno-unused-parameter
    -Wno-missing-field-initializers)
if(SC_WERROR)
  list(APPEND SC_CXX_WARNINGS -Werror)
endif()
target_compile_options(shearcast PRIVATE "$<$<COMPILE_LANGUAGE:C>:${SC_WARNINGS}>"
                       "$<$<COMPILE_LANGUAGE:CXX>:${SC_CXX_WARNINGS}>")
# Vector code must do exactly the scalar code's float operations: no FMA
# contraction anywhere (tested: every instruction set gives the same bits).
target_compile_options(shearcast PUBLIC -ffp-contract=off)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set_source_files_properties(${PROJECT_SOURCE_DIR}/src/engine/kernel_avx2.c
    PROPERTIES COMPILE_OPTIONS "-mavx2")
  set_source_files_properties(${PROJECT_SOURCE_DIR}/src/engine/kernel_sse2.c
    PROPERTIES COMPILE_OPTIONS "-msse2")
endif()
target_link_libraries(shearcast
  PUBLIC PNG::PNG ${NIFTI2_LIBRARY} ${ZNZ_LIBRARY} ZLIB::ZLIB BZip2::BZip2 PkgConfig::JANSSON
         ${TEEM_LIBRARY} PkgConfig::TURBOJPEG PkgConfig::WEBP ${GDCM_LIBRARIES} Threads::Threads m)

# MPI (optional): the MPI engines.  The runtime on MPI is
# src/engine/mpi_world.c and the grid's Cartesian hand-over comm_mpi.c, the
# only files that include mpi.h; without them the library runs as one rank
# (mpi_single.c) and the MPI engines say "not built".
# -DCMAKE_DISABLE_FIND_PACKAGE_MPI=ON builds without MPI on a machine that
# has it.
find_package(MPI COMPONENTS C)
if(MPI_C_FOUND)
  target_sources(shearcast PRIVATE ${PROJECT_SOURCE_DIR}/src/engine/mpi_world.c
                                   ${PROJECT_SOURCE_DIR}/src/engine/comm_mpi.c)
  target_compile_definitions(shearcast PUBLIC SC_HAVE_MPI=1)
  target_link_libraries(shearcast PUBLIC MPI::MPI_C)
  message(STATUS "shearcast: MPI found (${MPI_C_VERSION}): engine mpi-columns built")
else()
  message(STATUS "shearcast: no MPI: engine mpi-columns not built")
endif()

# The render server (shearcast serve) and the client library it is driven
# with (shearcast client, the tests): WebSocket through libwebsockets.
file(GLOB SC_SERVER_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/server/*.c)
add_library(shearcast_server STATIC ${SC_SERVER_SOURCES})
target_include_directories(shearcast_server PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_options(shearcast_server PRIVATE ${SC_WARNINGS})
target_compile_definitions(shearcast_server PRIVATE
  SC_WEB_DIR="${PROJECT_SOURCE_DIR}/web")
target_link_libraries(shearcast_server PUBLIC shearcast PkgConfig::LWS)

file(GLOB SC_CLIENT_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/client/*.c)
add_library(shearcast_client STATIC ${SC_CLIENT_SOURCES})
target_include_directories(shearcast_client PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_options(shearcast_client PRIVATE ${SC_WARNINGS})
target_link_libraries(shearcast_client PUBLIC shearcast PkgConfig::LWS)

file(GLOB SC_CLI_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/cli/*.c)
add_executable(shearcast-cli ${SC_CLI_SOURCES})
set_target_properties(shearcast-cli PROPERTIES OUTPUT_NAME shearcast)
target_compile_options(shearcast-cli PRIVATE ${SC_WARNINGS})
target_link_libraries(shearcast-cli PRIVATE shearcast_server shearcast_client shearcast)

# The benchmark program (bench/: the library shearcast_bench, whose entry
# `shearcast bench` calls) and its anchors (VolPack, VTK), built only when
# their packages are present.
add_subdirectory(bench)
target_link_libraries(shearcast-cli PRIVATE shearcast_bench)

# The installed package: libshearcast.so, headers, pkg-config, the CMake
# package, the command, the web client, the man page (cmake/package.cmake).
include(cmake/package.cmake)
add_subdirectory(python)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()

# Fuzz targets, their seed corpora and their replay tests (fuzz/README.md).
add_subdirectory(fuzz)
