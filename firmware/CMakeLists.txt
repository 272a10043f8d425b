# zenith_firmware: the device program's logic. Each subfolder adds its sources to this target.
add_library(zenith_firmware INTERFACE)
target_link_libraries(zenith_firmware INTERFACE zenith_calib zenith_catalog zenith_hal)
