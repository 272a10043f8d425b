file(GLOB hal_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
if(hal_test_sources)
  zenith_add_test_binary(hal_tests SOURCES ${hal_test_sources} heap_counter.cpp
    LIBS zenith_hal zenith_hal_frame_file zenith_hal_replay)
endif()
