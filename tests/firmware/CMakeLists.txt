file(GLOB firmware_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
if(firmware_test_sources)
  zenith_add_test_binary(firmware_tests SOURCES ${firmware_test_sources} LIBS zenith_firmware)
endif()
