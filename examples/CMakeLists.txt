# The examples, built against an installed shearcast:
#   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=PREFIX
#   cmake --build build-examples
cmake_minimum_required(VERSION 3.16)
project(shearcast_examples LANGUAGES C)

find_package(shearcast 0.1 REQUIRED)

add_executable(render render.c)
target_link_libraries(render PRIVATE shearcast::shearcast)

# The same program linked with the static library (libshearcast.a and the
# libraries it needs, shearcast::shearcast_static).
add_executable(render-static render.c)
target_link_libraries(render-static PRIVATE shearcast::shearcast_static)
