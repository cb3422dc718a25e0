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
    -Wno-unused-parameter -Wvla)
if(SC_WERROR)
  list(APPEND SC_WARNINGS -Werror)
endif()

find_package(PkgConfig REQUIRED)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(NIFTI REQUIRED CONFIG)
find_package(Teem REQUIRED CONFIG)
pkg_check_modules(JANSSON REQUIRED IMPORTED_TARGET jansson)

file(GLOB_RECURSE SC_LIB_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*.c)
add_library(shearcast STATIC ${SC_LIB_SOURCES})
target_include_directories(shearcast
  PUBLIC ${PROJECT_SOURCE_DIR}/include
  PRIVATE ${PROJECT_SOURCE_DIR}/src ${Teem_INCLUDE_DIRS})
target_compile_definitions(shearcast PUBLIC _POSIX_C_SOURCE=200809L)
target_compile_options(shearcast PRIVATE ${SC_WARNINGS})
target_link_libraries(shearcast
  PUBLIC PNG::PNG ZLIB::ZLIB NIFTI::nifti2 NIFTI::niftiio PkgConfig::JANSSON
         ${Teem_LIBRARIES} m)
target_link_directories(shearcast PUBLIC ${Teem_LIBRARY_DIRS} /usr/lib)

file(GLOB SC_CLI_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/cli/*.c)
add_executable(shearcast-cli ${SC_CLI_SOURCES})
set_target_properties(shearcast-cli PROPERTIES OUTPUT_NAME shearcast)
target_compile_options(shearcast-cli PRIVATE ${SC_WARNINGS})
target_link_libraries(shearcast-cli PRIVATE shearcast)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
