# zenith_hal_flash_file: a file that follows the NOR flash rules (host, tests, simulations).
add_library(zenith_hal_flash_file STATIC)
target_sources(zenith_hal_flash_file PRIVATE file_flash.cpp)
zenith_core_library(zenith_hal_flash_file)
target_link_libraries(zenith_hal_flash_file PUBLIC zenith_hal)
set_property(GLOBAL APPEND PROPERTY ZENITH_HAL_BACKENDS zenith_hal_flash_file)
