# zenith_hal_usb: the usb:VID:PID camera (libusb-1.0 asynchronous bulk, PROTOCOL.md).
add_library(zenith_hal_usb STATIC)
target_sources(zenith_hal_usb PRIVATE usb_camera.cpp)
zenith_core_library(zenith_hal_usb)
target_link_libraries(zenith_hal_usb PUBLIC zenith_hal PRIVATE PkgConfig::LIBUSB)
set_property(GLOBAL APPEND PROPERTY ZENITH_HAL_BACKENDS zenith_hal_usb)
