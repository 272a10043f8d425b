# catalog_tests: every *_test.cpp here. They use the default catalog the build makes (built
# once per build tree by the target zenith_catalog_default) and the builder library for
# in-process builds. In cross builds tools/ is OFF, so the builder folder is added from here:
# it is then compiled for the target and run under the emulator.
file(GLOB catalog_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
if(catalog_test_sources)
  if(NOT TARGET zenith_catalog_default)
    add_subdirectory(${PROJECT_SOURCE_DIR}/tools/catalog_builder
      ${CMAKE_BINARY_DIR}/tools/catalog_builder)
  endif()
  if(NOT TARGET zenith_patterns_default)
    add_subdirectory(${PROJECT_SOURCE_DIR}/tools/pattern_builder
      ${CMAKE_BINARY_DIR}/tools/pattern_builder)
  endif()
  zenith_add_test_binary(catalog_tests SOURCES ${catalog_test_sources}
    LIBS zenith_catalog zenith_catalog_builder zenith_pattern_builder zenith_test_heap_counter)
  add_dependencies(catalog_tests zenith_catalog_default zenith_patterns_default)
  get_target_property(zenith_default_catalog zenith_catalog_default ZENITH_CATALOG_FILE)
  get_target_property(zenith_default_patterns zenith_patterns_default ZENITH_PATTERN_FILE)
  target_compile_definitions(catalog_tests PRIVATE
    ZENITH_DEFAULT_CATALOG="${zenith_default_catalog}"
    ZENITH_DEFAULT_PATTERNS="${zenith_default_patterns}"
    ZENITH_STELLARIUM_DIR="${ZENITH_STELLARIUM_DIR}"
    ZENITH_CATALOG_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
endif()
