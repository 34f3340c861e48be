# Fuzz targets (docs: fuzz/README.md). Added from tests/CMakeLists.txt.
#
# Always: one replay driver per target (replay_TARGET: the target's LLVMFuzzerTestOneInput
# called on every file given, no libFuzzer needed) and a ctest fuzz_TARGET that replays
# fuzz/corpus/TARGET/ and fuzz/crashers/TARGET/, skipping the known failures listed in
# fuzz/crashers/known-failures.txt (each also shows up as a disabled test).
# With -DHOCT_FUZZ=ON (clang only; use a build folder of its own, with -DHOCT_SANITIZE=ON):
# the library is also compiled with libFuzzer's coverage instrumentation and a libFuzzer
# binary fuzz_TARGET is built per target (fuzz/run.sh does all this).
option(HOCT_FUZZ "Build libFuzzer binaries of the fuzz targets (clang)" OFF)

set(HOCT_FUZZ_DIR ${CMAKE_CURRENT_SOURCE_DIR})
set(HOCT_FUZZ_KNOWN ${HOCT_FUZZ_DIR}/crashers/known-failures.txt)

if(HOCT_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "HOCT_FUZZ needs clang (cmake -DCMAKE_C_COMPILER=clang ...)")
  endif()
  # No target reads DICOM, and GDCM's C++ would need clang++ and UBSan's C++ runtime.
  if(HOCT_DICOM_LIBS)
    message(FATAL_ERROR "HOCT_FUZZ needs -DHOCT_DICOM=OFF (fuzz/run.sh passes it)")
  endif()
  # coverage instrumentation for the library too, so that the fuzzer sees inside it
  target_compile_options(hoct_objects PRIVATE -fsanitize=fuzzer-no-link)
  if(NOT HOCT_SANITIZE)
    message(WARNING "HOCT_FUZZ without HOCT_SANITIZE: the fuzzer will only see crashes, "
      "not memory errors or undefined behaviour")
  endif()
endif()

add_library(hoct_fuzz_util STATIC fuzz_util.c)
target_compile_definitions(hoct_fuzz_util PUBLIC _POSIX_C_SOURCE=200809L)
target_link_libraries(hoct_fuzz_util PUBLIC ZLIB::ZLIB)
if(HOCT_FUZZ)
  target_compile_options(hoct_fuzz_util PRIVATE -fsanitize=fuzzer-no-link)
endif()

# hoct_fuzz_target(NAME SOURCE [DEFS...]): replay_NAME always, fuzz_NAME with HOCT_FUZZ.
function(hoct_fuzz_target name src)
  foreach(kind replay fuzz)
    if(kind STREQUAL "fuzz" AND NOT HOCT_FUZZ)
      continue()
    endif()
    set(exe ${kind}_${name})
    if(kind STREQUAL "replay")
      add_executable(${exe} ${src} replay.c)
    else()
      add_executable(${exe} ${src})
      target_compile_options(${exe} PRIVATE -fsanitize=fuzzer)
      target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
    endif()
    target_compile_definitions(${exe} PRIVATE ${ARGN})
    # the public API only (the .hoct checksums are recomputed by fuzz_util.c itself)
    target_link_libraries(${exe} PRIVATE hoct hoct_fuzz_util m)
  endforeach()
  add_test(NAME fuzz_${name} COMMAND replay_${name} --known ${HOCT_FUZZ_KNOWN}
    ${HOCT_FUZZ_DIR}/corpus/${name} ${HOCT_FUZZ_DIR}/crashers/${name})
  set_tests_properties(fuzz_${name} PROPERTIES TIMEOUT 600 LABELS fuzz)
endfunction()

hoct_fuzz_target(nrrd fuzz_volume.c FUZZ_FORMAT=1)
hoct_fuzz_target(nhdr fuzz_volume.c FUZZ_FORMAT=2)
hoct_fuzz_target(nifti fuzz_volume.c FUZZ_FORMAT=3)
hoct_fuzz_target(nifti_gz fuzz_volume.c FUZZ_FORMAT=4)
hoct_fuzz_target(mha fuzz_volume.c FUZZ_FORMAT=5)
hoct_fuzz_target(vtk fuzz_volume.c FUZZ_FORMAT=6)
hoct_fuzz_target(raw fuzz_volume.c FUZZ_FORMAT=7)
hoct_fuzz_target(hoct fuzz_hoct.c)
hoct_fuzz_target(focus fuzz_focus.c)
hoct_fuzz_target(roundtrip fuzz_roundtrip.c)
hoct_fuzz_target(scene fuzz_scene.c)

# The known failures, one disabled test each, so that ctest's summary lists them.
if(EXISTS ${HOCT_FUZZ_KNOWN})
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${HOCT_FUZZ_KNOWN})
  file(STRINGS ${HOCT_FUZZ_KNOWN} known_lines)
  foreach(line ${known_lines})
    string(REGEX REPLACE "#.*" "" line "${line}")
    string(STRIP "${line}" line)
    if(line STREQUAL "")
      continue()
    endif()
    string(REGEX MATCH "^[^/]+" tgt "${line}")
    string(MAKE_C_IDENTIFIER "${line}" id)
    add_test(NAME fuzz_known_${id} COMMAND replay_${tgt} ${HOCT_FUZZ_DIR}/crashers/${line})
    set_tests_properties(fuzz_known_${id} PROPERTIES DISABLED TRUE LABELS fuzz)
  endforeach()
endif()
