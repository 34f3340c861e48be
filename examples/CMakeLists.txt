# The examples, built against an installed hoct:
#   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=/where/hoct/is/installed
cmake_minimum_required(VERSION 3.25)
project(hoct_examples LANGUAGES C)
set(CMAKE_C_STANDARD 11)
find_package(hoct 0.1 REQUIRED)
add_executable(roundtrip roundtrip.c)
target_link_libraries(roundtrip PRIVATE hoct::hoct)
add_executable(roundtrip_static roundtrip.c)
target_link_libraries(roundtrip_static PRIVATE hoct::static)
