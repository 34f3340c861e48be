cmake_minimum_required(VERSION 3.25)
project(hoct VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
set(CMAKE_C_FLAGS_RELWITHDEBINFO "-O2 -g")

option(HOCT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

# -ffp-contract=off: the shared interpolation must give the same bits on every machine.
add_compile_options(-Wall -Wextra -ffp-contract=off)
if(HOCT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)
find_package(ZLIB REQUIRED)
find_package(Threads REQUIRED)
# zstd, Teem, NIfTI and cJSON through their own CMake packages where those work
# (dpkg -L libzstd-dev libteem-dev libnifti2-dev libcjson-dev | grep -E 'cmake|\.pc'), by
# name otherwise; hoctConfig.cmake finds the same packages again for a static link.
#  - zstd (zstdConfig.cmake) and cJSON (cJSONConfig.cmake): their imported targets.
#  - Teem: Debian's TeemConfig.cmake gives the prefix and the include folder, but its target
#    'teem' points at the Debian build machine's /build/.../libteem.so.1.12.0: it is used
#    only where that file exists, else libteem is found by name under Teem's prefix.
#  - NIfTI: Debian's NIFTIConfig.cmake (libnifti2-dev) names /usr/lib/libznz.so.3.0.0, which
#    is not installed (the libraries are in /usr/lib/x86_64-linux-gnu), and find_package
#    then stops the configure with an error. So the package is used only when every file its
#    targets name exists; otherwise niftiio and znz are found by name.
#  Neither Teem nor NIfTI ships a pkg-config file.
find_package(zstd CONFIG QUIET)
if(TARGET zstd::libzstd_shared)
  set(ZSTD_LIBRARY zstd::libzstd_shared)
  get_target_property(ZSTD_INCLUDE_DIR zstd::libzstd_shared INTERFACE_INCLUDE_DIRECTORIES)
else()
  find_path(ZSTD_INCLUDE_DIR zstd.h REQUIRED)
  find_library(ZSTD_LIBRARY zstd REQUIRED)
endif()
find_package(Teem CONFIG QUIET)
if(TARGET teem)
  get_target_property(HOCT_TEEM_LOCATION teem LOCATION)
endif()
find_path(TEEM_INCLUDE_DIR teem/nrrd.h HINTS ${Teem_INCLUDE_DIRS} REQUIRED)
if(HOCT_TEEM_LOCATION AND EXISTS "${HOCT_TEEM_LOCATION}")
  set(TEEM_LIBRARY teem)
else()
  if(TARGET teem)
    message(STATUS "hoct: Teem's CMake package names ${HOCT_TEEM_LOCATION}, which does not "
      "exist: libteem is found by name under ${Teem_ROOT_DIR}")
  endif()
  find_library(TEEM_LIBRARY teem HINTS ${Teem_LIBRARY_DIRS} ${Teem_ROOT_DIR}/lib PATHS /usr/lib
    REQUIRED)
endif()
find_path(HOCT_NIFTI_PKG NIFTITargets.cmake PATH_SUFFIXES share/cmake/NIFTI lib/cmake/NIFTI
  lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/NIFTI NO_CACHE)
set(HOCT_NIFTI_PKG_OK 0)
if(HOCT_NIFTI_PKG)
  # the prefix NIFTITargets.cmake computes: three folders above its own
  get_filename_component(HOCT_NIFTI_PREFIX "${HOCT_NIFTI_PKG}/../../.." ABSOLUTE)
  file(GLOB HOCT_NIFTI_CONFIGS "${HOCT_NIFTI_PKG}/NIFTITargets-*.cmake")
  set(HOCT_NIFTI_PKG_OK 1)
  foreach(f ${HOCT_NIFTI_CONFIGS})
    file(STRINGS "${f}" HOCT_NIFTI_LOCS REGEX "IMPORTED_LOCATION")
    foreach(line ${HOCT_NIFTI_LOCS})
      string(REGEX REPLACE ".*\"(.*)\".*" "\\1" loc "${line}")
      string(REPLACE "\${_IMPORT_PREFIX}" "${HOCT_NIFTI_PREFIX}" loc "${loc}")
      if(NOT EXISTS "${loc}" AND HOCT_NIFTI_PKG_OK)
        set(HOCT_NIFTI_PKG_OK 0)
        set(HOCT_NIFTI_MISSING "${loc}")
      endif()
    endforeach()
  endforeach()
  if(NOT HOCT_NIFTI_PKG_OK)
    message(STATUS "hoct: NIfTI's CMake package names ${HOCT_NIFTI_MISSING}, which does not "
      "exist: niftiio and znz are found by name")
  endif()
endif()
if(HOCT_NIFTI_PKG_OK)
  find_package(NIFTI CONFIG REQUIRED)
  set(NIFTI_LIBRARY NIFTI::niftiio)
  set(ZNZ_LIBRARY NIFTI::znz)
  get_target_property(NIFTI_INCLUDE_DIR NIFTI::niftiio INTERFACE_INCLUDE_DIRECTORIES)
else()
  find_path(NIFTI_INCLUDE_DIR nifti1_io.h PATH_SUFFIXES nifti REQUIRED)
  find_library(NIFTI_LIBRARY niftiio REQUIRED)
  find_library(ZNZ_LIBRARY znz REQUIRED)
endif()
# Rendering: PNG out (libpng-dev) and scene files (libcjson-dev).
find_package(PNG REQUIRED)
find_package(cJSON CONFIG QUIET)
find_path(CJSON_INCLUDE_DIR cjson/cJSON.h HINTS ${CJSON_INCLUDE_DIRS} REQUIRED)
if(TARGET cjson)
  set(CJSON_LIBRARY cjson)
else()
  find_library(CJSON_LIBRARY cjson REQUIRED)
endif()

# The OpenGL renderer (src/render/gl.c): EGL and OpenGL from glvnd (libegl-dev, libgl-dev) and
# a driver at run time (libegl-mesa0 and libgl1-mesa-dri: llvmpipe, or a GPU's). Without them
# the library is built without it and hoct_render_gl answers 'built without OpenGL'.
option(HOCT_GL "Build the OpenGL renderer when EGL and OpenGL are found" ON)
set(HOCT_GL_LIBS "")
if(HOCT_GL)
  find_package(OpenGL COMPONENTS OpenGL EGL)
  if(OpenGL_OpenGL_FOUND AND OpenGL_EGL_FOUND)
    set(HOCT_GL_LIBS OpenGL::OpenGL OpenGL::EGL)
    message(STATUS "hoct: the OpenGL renderer is built (EGL: ${OPENGL_egl_LIBRARY})")
  else()
    message(STATUS "hoct: built without OpenGL (no libEGL/libOpenGL: apt install libegl-dev "
      "libgl-dev); the gl renderer reports 'built without OpenGL'")
  endif()
endif()

# DICOM series in (src/io/dicom.cc) through GDCM (libgdcm-dev), in C++. Without it the
# library is built without DICOM and reading a folder answers 'built without DICOM'.
option(HOCT_DICOM "Read DICOM series through GDCM when it is found" ON)
set(HOCT_DICOM_LIBS "")
if(HOCT_DICOM)
  find_package(GDCM CONFIG QUIET)
  if(GDCM_FOUND AND TARGET gdcmMSFF)
    enable_language(CXX)
    set(CMAKE_CXX_STANDARD 17)
    set(CMAKE_CXX_STANDARD_REQUIRED ON)
    set(CMAKE_CXX_EXTENSIONS OFF)
    set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g")
    # stdc++: the C programs that link libhoct.a link the C++ runtime too.
    set(HOCT_DICOM_LIBS gdcmMSFF gdcmDSED gdcmCommon stdc++)
    message(STATUS "hoct: DICOM is read through GDCM ${GDCM_VERSION}")
  else()
    message(STATUS "hoct: built without DICOM (no GDCM: apt install libgdcm-dev); reading "
      "a folder or .dcm reports 'built without DICOM'")
  endif()
else()
  message(STATUS "hoct: built without DICOM (HOCT_DICOM=OFF)")
endif()

# One folder per pipeline stage (src/surface/gen/ is a build-time generator, not library code).
file(GLOB_RECURSE HOCT_SOURCES CONFIGURE_DEPENDS src/*.c)
list(FILTER HOCT_SOURCES EXCLUDE REGEX "/src/surface/gen/")
if(HOCT_DICOM_LIBS)
  list(APPEND HOCT_SOURCES ${CMAKE_SOURCE_DIR}/src/io/dicom.cc)
endif()
# The objects are built once, position independent and with hidden visibility (HOCT_API marks
# the public API), and make libhoct.so, libhoct.a and, for the tests that reach inside,
# libhoct_internal.a.
add_library(hoct_objects OBJECT ${HOCT_SOURCES})
set_target_properties(hoct_objects PROPERTIES POSITION_INDEPENDENT_CODE ON
  C_VISIBILITY_PRESET hidden)
target_include_directories(hoct_objects PUBLIC include PRIVATE src ${ZSTD_INCLUDE_DIR}
  ${TEEM_INCLUDE_DIR} ${NIFTI_INCLUDE_DIR} ${PNG_INCLUDE_DIRS} ${CJSON_INCLUDE_DIR})
target_compile_definitions(hoct_objects PRIVATE _POSIX_C_SOURCE=200809L)
if(HOCT_DICOM_LIBS)
  target_compile_definitions(hoct_objects PRIVATE HOCT_HAVE_DICOM=1)
  target_include_directories(hoct_objects PRIVATE ${GDCM_INCLUDE_DIRS})
  set_target_properties(hoct_objects PROPERTIES CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
endif()
if(HOCT_GL_LIBS)
  target_compile_definitions(hoct_objects PRIVATE HOCT_HAVE_GL=1)
  target_include_directories(hoct_objects PRIVATE ${OPENGL_INCLUDE_DIR} ${OPENGL_EGL_INCLUDE_DIRS})
endif()
set(HOCT_DEPS ZLIB::ZLIB ${ZSTD_LIBRARY} ${TEEM_LIBRARY} ${NIFTI_LIBRARY} ${ZNZ_LIBRARY}
  ${PNG_LIBRARIES} ${CJSON_LIBRARY} ${HOCT_GL_LIBS} ${HOCT_DICOM_LIBS} m Threads::Threads)
# libhoct.a holds one object, the library linked together (ld -r) with its hidden symbols made
# local (and the C++ code of GDCM's headers, _Z*: the public API is C), so that a program
# linking it statically sees only the public API, as with the .so.
set(HOCT_MERGED ${CMAKE_BINARY_DIR}/hoct_public.o)
add_custom_command(OUTPUT ${HOCT_MERGED}
  COMMAND ${CMAKE_LINKER} -r -o ${HOCT_MERGED} $<TARGET_OBJECTS:hoct_objects>
  COMMAND ${CMAKE_OBJCOPY} --localize-hidden --wildcard "--localize-symbol=_Z*" ${HOCT_MERGED}
  DEPENDS hoct_objects $<TARGET_OBJECTS:hoct_objects>
  COMMAND_EXPAND_LISTS VERBATIM
  COMMENT "Linking the library's objects into one, internal symbols local")
add_library(hoct STATIC ${HOCT_MERGED})
set_target_properties(hoct PROPERTIES LINKER_LANGUAGE C)
add_library(hoct_shared SHARED $<TARGET_OBJECTS:hoct_objects>)
add_library(hoct_internal STATIC $<TARGET_OBJECTS:hoct_objects>)
set_target_properties(hoct_shared PROPERTIES OUTPUT_NAME hoct VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR})
foreach(lib hoct hoct_shared hoct_internal)
  target_include_directories(${lib} PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${lib} PRIVATE ${HOCT_DEPS})
endforeach()
# Installed as hoct::hoct (shared) and hoct::static.
set_target_properties(hoct_shared PROPERTIES EXPORT_NAME hoct)
set_target_properties(hoct PROPERTIES EXPORT_NAME static)

file(GLOB HOCT_CLI_SOURCES CONFIGURE_DEPENDS cli/*.c)
if(HOCT_CLI_SOURCES)
  add_executable(hoct-cli ${HOCT_CLI_SOURCES})
  set_target_properties(hoct-cli PROPERTIES OUTPUT_NAME hoct)
  target_include_directories(hoct-cli PRIVATE cli)
  target_compile_definitions(hoct-cli PRIVATE _POSIX_C_SOURCE=200809L)
  target_link_libraries(hoct-cli PRIVATE hoct m)
endif()

# hoct-mpi: the build shared by the processes of an MPI job (Open MPI: libopenmpi-dev), where
# MPI is found; the library itself never links MPI. It uses the library's internals
# (src/tree/tree_internal.h) and the CLI's option helpers.
find_package(MPI COMPONENTS C QUIET)
if(MPI_C_FOUND AND TARGET hoct-cli)
  add_executable(hoct-mpi mpi/hoct_mpi.c cli/util.c)
  target_include_directories(hoct-mpi PRIVATE cli src)
  target_compile_definitions(hoct-mpi PRIVATE _POSIX_C_SOURCE=200809L)
  target_link_libraries(hoct-mpi PRIVATE hoct_internal MPI::MPI_C m)
  install(TARGETS hoct-mpi RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  message(STATUS "hoct-mpi: with MPI ${MPI_C_VERSION}")
else()
  message(STATUS "hoct-mpi: not built (no MPI for C; Debian: libopenmpi-dev)")
endif()

# Stages that generate code at build time add their rules here.
include(src/surface/surface.cmake OPTIONAL)

# cmake --install: headers, libhoct.a and libhoct.so, the hoct program and its man page, a
# CMake package (find_package(hoct), targets hoct::hoct and hoct::static) and a pkg-config
# file (hoct.pc).
include(CMakePackageConfigHelpers)
install(TARGETS hoct hoct_shared EXPORT hoctTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
if(TARGET hoct-cli)
  install(TARGETS hoct-cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h")
install(FILES docs/hoct.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
install(EXPORT hoctTargets NAMESPACE hoct:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hoct)
if(HOCT_GL_LIBS)
  set(HOCT_GL_FOUND_FOR_CONFIG 1)
else()
  set(HOCT_GL_FOUND_FOR_CONFIG 0)
endif()
# which dependencies libhoct.a names as imported targets, for hoctConfig.cmake to find again
foreach(dep ZSTD TEEM NIFTI CJSON)
  if(TARGET ${${dep}_LIBRARY})
    set(HOCT_${dep}_TARGET_FOR_CONFIG 1)
  else()
    set(HOCT_${dep}_TARGET_FOR_CONFIG 0)
  endif()
endforeach()
if(HOCT_DICOM_LIBS)
  set(HOCT_DICOM_FOUND_FOR_CONFIG 1)
  set(HOCT_PC_DICOM "-lgdcmMSFF -lgdcmDSED -lgdcmCommon -lstdc++ ")
else()
  set(HOCT_DICOM_FOUND_FOR_CONFIG 0)
endif()
configure_package_config_file(cmake/hoctConfig.cmake.in
  ${CMAKE_BINARY_DIR}/hoctConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hoct)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/hoctConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/hoctConfig.cmake ${CMAKE_BINARY_DIR}/hoctConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hoct)
# The .pc finds its prefix from its own place, so that an installed tree can be moved.
file(RELATIVE_PATH HOCT_PC_UP "/p/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/p")
if(HOCT_GL_LIBS)
  set(HOCT_PC_GL "-lOpenGL -lEGL ")
endif()
configure_file(cmake/hoct.pc.in ${CMAKE_BINARY_DIR}/hoct.pc @ONLY)
install(FILES ${CMAKE_BINARY_DIR}/hoct.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

enable_testing()
add_subdirectory(tests)
if(EXISTS ${CMAKE_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
# The Python module (python/hoct/, cffi over libhoct.so) and its pytest suite.
if(EXISTS ${CMAKE_SOURCE_DIR}/python/CMakeLists.txt)
  add_subdirectory(python)
endif()
