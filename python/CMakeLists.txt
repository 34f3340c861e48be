# The Python module (python/hoct/): cffi in ABI mode over libhoct.so, so nothing here is
# compiled. The build tree gets an importable copy in build/python (PYTHONPATH=build/python)
# whose _paths.py names the built library; cmake --install puts the package under the prefix
# in HOCT_PYTHON_INSTALL_DIR, with a _paths.py that finds the installed library from there.
set(HOCT_PYTHON_INSTALL_DIR "lib/python3/dist-packages" CACHE STRING
  "where cmake --install puts the hoct Python package, relative to the prefix")
file(GLOB HOCT_PY_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/hoct/*.py
  ${CMAKE_CURRENT_SOURCE_DIR}/hoct/hoct.cdef)
list(FILTER HOCT_PY_FILES EXCLUDE REGEX "/_paths\\.py$")
set(HOCT_PY_BUILD ${CMAKE_BINARY_DIR}/python/hoct)
add_custom_command(OUTPUT ${HOCT_PY_BUILD}/.copied
  COMMAND ${CMAKE_COMMAND} -E make_directory ${HOCT_PY_BUILD}
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${HOCT_PY_FILES} ${HOCT_PY_BUILD}
  COMMAND ${CMAKE_COMMAND} -E touch ${HOCT_PY_BUILD}/.copied
  DEPENDS ${HOCT_PY_FILES} COMMAND_EXPAND_LISTS VERBATIM
  COMMENT "Copying the hoct Python package into the build tree")
add_custom_target(hoct_python ALL DEPENDS ${HOCT_PY_BUILD}/.copied hoct_shared)
file(GENERATE OUTPUT ${HOCT_PY_BUILD}/_paths.py
  CONTENT "# Written by CMake: the library this build tree's package loads.
LIBRARY = \"$<TARGET_FILE:hoct_shared>\"\n")

set(HOCT_PY_LIB "libhoct.so.${PROJECT_VERSION_MAJOR}")
if(IS_ABSOLUTE "${HOCT_PYTHON_INSTALL_DIR}" OR IS_ABSOLUTE "${CMAKE_INSTALL_LIBDIR}")
  set(HOCT_PY_REL "${CMAKE_INSTALL_FULL_LIBDIR}/${HOCT_PY_LIB}")
else()
  # relative, so that an installed tree can be moved (as hoct.pc does)
  file(RELATIVE_PATH HOCT_PY_REL "/p/${HOCT_PYTHON_INSTALL_DIR}/hoct"
    "/p/${CMAKE_INSTALL_LIBDIR}/${HOCT_PY_LIB}")
endif()
file(WRITE ${CMAKE_BINARY_DIR}/python-install/_paths.py
  "# Written by cmake --install: the installed library, relative to this folder.
LIBRARY = \"${HOCT_PY_REL}\"\n")
install(FILES ${HOCT_PY_FILES} ${CMAKE_BINARY_DIR}/python-install/_paths.py
  DESTINATION ${HOCT_PYTHON_INSTALL_DIR}/hoct)

# pytest under ctest: the tests compare against numpy (and nibabel, and the raw scans read with
# numpy.fromfile), never against the module itself. Under the sanitizers the interpreter,
# which is not built with them, loads ASan's runtime first (tests/run_sanitized.py).
if(HOCT_PYTHON)
  set(HOCT_PY_ENV PYTHONPATH=${CMAKE_BINARY_DIR}/python HOCT_DATA_DIR=${HOCT_DATA_DIR}
    HOCT_CLI=$<TARGET_FILE:hoct-cli> HOCT_BUILD_DIR=${CMAKE_BINARY_DIR}
    HOCT_CMAKE=${CMAKE_COMMAND} HOCT_PYTHON_INSTALL_DIR=${HOCT_PYTHON_INSTALL_DIR}
    PYTHONDONTWRITEBYTECODE=1)
  set(HOCT_PY_RUN ${HOCT_PYTHON})
  if(HOCT_SANITIZE)
    execute_process(COMMAND ${CMAKE_C_COMPILER} -print-file-name=libasan.so
      OUTPUT_VARIABLE HOCT_LIBASAN OUTPUT_STRIP_TRAILING_WHITESPACE)
    set(HOCT_PY_RUN ${HOCT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/tests/run_sanitized.py
      ${HOCT_LIBASAN} $<TARGET_FILE:hoct_shared> -- ${HOCT_PYTHON})
  endif()
  add_test(NAME python COMMAND ${HOCT_PY_RUN} -m pytest -q -p no:cacheprovider
    ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python PROPERTIES ENVIRONMENT "${HOCT_PY_ENV}" TIMEOUT 600)
endif()
