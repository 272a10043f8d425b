file(GLOB catalog_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
if(catalog_test_sources)
  zenith_add_test_binary(catalog_tests SOURCES ${catalog_test_sources} LIBS zenith_catalog)
endif()
