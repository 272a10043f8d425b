# zenith_firmware: the device program's logic. Each subfolder adds its sources to this target.
add_library(zenith_firmware STATIC)
zenith_core_library(zenith_firmware)
target_link_libraries(zenith_firmware PUBLIC zenith_calib zenith_catalog zenith_hal)

add_subdirectory(attitude)
add_subdirectory(sim)
add_subdirectory(image)
add_subdirectory(protocol)
add_subdirectory(store)
add_subdirectory(pipeline)
add_subdirectory(daemon)
