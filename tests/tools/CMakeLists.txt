file(GLOB tools_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
if(tools_test_sources)
  zenith_add_test_binary(tools_tests SOURCES ${tools_test_sources} LIBS zenith_firmware)
endif()
