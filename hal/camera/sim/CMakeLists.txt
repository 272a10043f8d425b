# zenith_hal_sim: the sky simulator's camera backend (renderer + SimCamera fed by a scene provider).
add_library(zenith_hal_sim STATIC)
target_sources(zenith_hal_sim PRIVATE sky_render.cpp sim_camera.cpp)
zenith_core_library(zenith_hal_sim)
target_link_libraries(zenith_hal_sim PUBLIC zenith_hal)
set_property(GLOBAL APPEND PROPERTY ZENITH_HAL_BACKENDS zenith_hal_sim)
