# zenith_hal_v4l2: the v4l2:/dev/videoN camera (mmap streaming through a syscall seam).
add_library(zenith_hal_v4l2 STATIC)
target_sources(zenith_hal_v4l2 PRIVATE v4l2_camera.cpp)
zenith_core_library(zenith_hal_v4l2)
target_link_libraries(zenith_hal_v4l2 PUBLIC zenith_hal)
set_property(GLOBAL APPEND PROPERTY ZENITH_HAL_BACKENDS zenith_hal_v4l2)
