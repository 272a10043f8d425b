# zenith_hal_replay: the replay:DIR_OR_FILES camera (recorded FITS/PGM frames).
add_library(zenith_hal_replay STATIC)
target_sources(zenith_hal_replay PRIVATE replay_camera.cpp)
zenith_core_library(zenith_hal_replay)
target_link_libraries(zenith_hal_replay PUBLIC zenith_hal zenith_hal_frame_file)
set_property(GLOBAL APPEND PROPERTY ZENITH_HAL_BACKENDS zenith_hal_replay)
