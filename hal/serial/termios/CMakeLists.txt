# zenith_hal_serial_termios: termios serial ports (/dev/ttyXXX[:baud]) and stdin/stdout.
add_library(zenith_hal_serial_termios STATIC)
target_sources(zenith_hal_serial_termios PRIVATE termios_serial_port.cpp)
zenith_core_library(zenith_hal_serial_termios)
target_link_libraries(zenith_hal_serial_termios PUBLIC zenith_hal)
set_property(GLOBAL APPEND PROPERTY ZENITH_HAL_BACKENDS zenith_hal_serial_termios)
