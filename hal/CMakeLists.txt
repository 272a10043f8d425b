# zenith_hal: hardware interfaces (headers); each backend is its own zenith_hal_<name> library.
add_library(zenith_hal INTERFACE)
target_link_libraries(zenith_hal INTERFACE zenith_common)
