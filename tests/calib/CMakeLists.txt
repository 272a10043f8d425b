file(GLOB calib_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
if(calib_test_sources)
  # ERFA only for the seed example's observed places (calib itself does not use it).
  zenith_add_test_binary(calib_tests SOURCES ${calib_test_sources} LIBS zenith_calib PkgConfig::ERFA
    zenith_test_heap_counter)
endif()
