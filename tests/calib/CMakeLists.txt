file(GLOB calib_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
if(calib_test_sources)
  zenith_add_test_binary(calib_tests SOURCES ${calib_test_sources} LIBS zenith_calib)
endif()
