# Every tests/test_*.c is one ctest program; shared helpers live in testutil.c.
# Tests find the shared scans through HOCT_DATA_DIR (default ../shared/data beside the repo).
get_filename_component(HOCT_DEFAULT_DATA "${CMAKE_SOURCE_DIR}/../shared/data" ABSOLUTE)
set(HOCT_DATA_DIR "${HOCT_DEFAULT_DATA}" CACHE PATH "the shared scans")
find_program(HOCT_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)

add_library(hoct_testutil STATIC testutil.c)
target_include_directories(hoct_testutil PUBLIC . ../src)
# The tests reach the stages' internal calls too: the library with its internal symbols.
target_link_libraries(hoct_testutil PUBLIC hoct_internal m)
target_compile_definitions(hoct_testutil PUBLIC _POSIX_C_SOURCE=200809L)

file(GLOB HOCT_TESTS CONFIGURE_DEPENDS test_*.c)
foreach(src ${HOCT_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE hoct_testutil)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES
    ENVIRONMENT "HOCT_DATA_DIR=${HOCT_DATA_DIR};HOCT_TEST_SRC=${CMAKE_CURRENT_SOURCE_DIR};HOCT_PYTHON=${HOCT_PYTHON};HOCT_CLI=$<TARGET_FILE:hoct-cli>"
    SKIP_RETURN_CODE 77 TIMEOUT 900)
endforeach()

# Shell-level tests of the CLI (tests/cli_*.sh).
file(GLOB HOCT_CLI_TESTS CONFIGURE_DEPENDS cli_*.sh)
foreach(src ${HOCT_CLI_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_test(NAME ${name} COMMAND sh ${src} $<TARGET_FILE:hoct-cli>)
  set_tests_properties(${name} PROPERTIES
    ENVIRONMENT "HOCT_DATA_DIR=${HOCT_DATA_DIR};HOCT_TEST_SRC=${CMAKE_CURRENT_SOURCE_DIR};HOCT_PYTHON=${HOCT_PYTHON}"
    SKIP_RETURN_CODE 77 TIMEOUT 900)
endforeach()

# The installed library: examples/ built against a copy installed in a temporary prefix.
if(HOCT_SANITIZE)
  set(HOCT_EXAMPLE_FLAGS "-fsanitize=address,undefined")
endif()
add_test(NAME install_example COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/install_example.sh
  ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR} "${HOCT_EXAMPLE_FLAGS}")
set_tests_properties(install_example PROPERTIES TIMEOUT 300)

# The architecture (CODING.md): stage order, no circles, one naming rule, exports.
if(HOCT_PYTHON)
  add_test(NAME layout COMMAND ${HOCT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_layout.py
    ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR} $<TARGET_FILE:hoct_shared> $<TARGET_FILE:hoct>)
endif()

# Fuzz targets: replay of fuzz/corpus/ and fuzz/crashers/ (and libFuzzer binaries with
# -DHOCT_FUZZ=ON); see fuzz/README.md.
add_subdirectory(${CMAKE_SOURCE_DIR}/fuzz ${CMAKE_BINARY_DIR}/fuzz)
