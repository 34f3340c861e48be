# The DiscMC case table is generated at build time by rule (src/surface/gen/discmc_gen.c) and
# compiled into libhoct; the generator fails the build when a rule check fails.
add_executable(hoct_discmc_gen ${CMAKE_CURRENT_LIST_DIR}/gen/discmc_gen.c
  ${CMAKE_CURRENT_LIST_DIR}/geom.c)
target_include_directories(hoct_discmc_gen PRIVATE ${CMAKE_SOURCE_DIR}/include
  ${CMAKE_SOURCE_DIR}/src)
set(HOCT_DISCMC_TABLE ${CMAKE_BINARY_DIR}/generated/discmc_table.c)
add_custom_command(OUTPUT ${HOCT_DISCMC_TABLE}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/generated
  COMMAND hoct_discmc_gen ${HOCT_DISCMC_TABLE}
  DEPENDS hoct_discmc_gen
  COMMENT "Generating the DiscMC case table"
  VERBATIM)
target_sources(hoct_objects PRIVATE ${HOCT_DISCMC_TABLE})
