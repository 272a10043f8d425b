# hal_tests links every registered hal backend (ZENITH_HAL_BACKENDS), so each backend's tests
# here find their library, including backends owned by other folders (hal/camera/sim).
file(GLOB hal_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
get_property(hal_backends GLOBAL PROPERTY ZENITH_HAL_BACKENDS)
if(hal_test_sources)
  zenith_add_test_binary(hal_tests SOURCES ${hal_test_sources} heap_counter.cpp
    LIBS zenith_hal ${hal_backends})
endif()
