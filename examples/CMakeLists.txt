# The examples, built against an installed shearcast:
#   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=PREFIX
#   cmake --build build-examples
cmake_minimum_required(VERSION 3.16)
project(shearcast_examples LANGUAGES C)

find_package(shearcast 0.1 REQUIRED)

add_executable(render render.c)
target_link_libraries(render PRIVATE shearcast::shearcast)
