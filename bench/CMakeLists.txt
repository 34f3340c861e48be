# bench_cut: cut selection and brick building (no peer: the paper's method is the baseline).
add_executable(bench_cut bench_cut.c)
target_compile_definitions(bench_cut PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(bench_cut PRIVATE hoct m)

# bench_msurface: multiresolution surfaces (paper Fig. 5) against full resolution.
add_executable(bench_msurface bench_msurface.c)
target_compile_definitions(bench_msurface PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(bench_msurface PRIVATE hoct m)

# bench_surface: the surface stage against VTK's flying edges (python3-vtk9), same run.
add_executable(bench_surface bench_surface.c)
target_compile_definitions(bench_surface PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(bench_surface PRIVATE hoct m)

# bench_render: the CPU renderer (frame times, Fig. 6 PSNR/SSIM) beside VTK's CPU ray caster.
add_executable(bench_render bench_render.c)
target_compile_definitions(bench_render PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(bench_render PRIVATE hoct m)

# bench_slabs: the slab reader (hoct/slab.h) against the whole-file read: time, peak RSS.
add_executable(bench_slabs bench_slabs.c)
target_compile_definitions(bench_slabs PRIVATE _POSIX_C_SOURCE=200809L _DEFAULT_SOURCE)
target_link_libraries(bench_slabs PRIVATE hoct ZLIB::ZLIB m)

# bench_large: issue 16's large-volume builds (unbounded, --memory, MPI) and a surface, each a
# child run of the hoct program, which it finds beside itself (../hoct) or at the built path.
add_executable(bench_large bench_large.c)
target_compile_definitions(bench_large PRIVATE _POSIX_C_SOURCE=200809L _DEFAULT_SOURCE)
target_link_libraries(bench_large PRIVATE m)
if(TARGET hoct-cli)
  target_compile_definitions(bench_large PRIVATE HOCT_BENCH_HOCT="$<TARGET_FILE:hoct-cli>")
  add_dependencies(bench_large hoct-cli)
endif()

# Benchmarks. bench_volume: the volume encoding (build, .hoct size, errors) against ZFP 1.0
# fixed-accuracy compression, both measured in the same run (see bench/README.md).
find_path(ZFP_INCLUDE_DIR zfp.h)
find_library(ZFP_LIBRARY zfp)
if(NOT ZFP_INCLUDE_DIR OR NOT ZFP_LIBRARY)
  message(STATUS "bench_volume: libzfp (zfp.h, libzfp) not found; skipping the target "
                 "(Debian: apt-get install libzfp-dev)")
  return()
endif()

add_executable(bench_volume bench_volume.c)
target_include_directories(bench_volume PRIVATE ${ZFP_INCLUDE_DIR})
target_compile_definitions(bench_volume PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(bench_volume PRIVATE hoct ${ZFP_LIBRARY} m)
# JPEG-LS (CharLS 2, Debian libcharls-dev) beside it, where it is installed
find_path(CHARLS_INCLUDE_DIR charls/charls.h)
find_library(CHARLS_LIBRARY charls)
if(CHARLS_INCLUDE_DIR AND CHARLS_LIBRARY)
  target_include_directories(bench_volume PRIVATE ${CHARLS_INCLUDE_DIR})
  target_compile_definitions(bench_volume PRIVATE HOCT_BENCH_CHARLS=1)
  target_link_libraries(bench_volume PRIVATE ${CHARLS_LIBRARY})
else()
  message(STATUS "bench_volume: CharLS (charls/charls.h, libcharls) not found; no JPEG-LS "
                 "columns (Debian: apt-get install libcharls-dev)")
endif()
