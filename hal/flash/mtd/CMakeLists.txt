# zenith_hal_flash_mtd: Linux MTD flash (/dev/mtdN) through a replaceable syscall seam.
add_library(zenith_hal_flash_mtd STATIC)
target_sources(zenith_hal_flash_mtd PRIVATE mtd_flash.cpp)
zenith_core_library(zenith_hal_flash_mtd)
target_link_libraries(zenith_hal_flash_mtd PUBLIC zenith_hal)
set_property(GLOBAL APPEND PROPERTY ZENITH_HAL_BACKENDS zenith_hal_flash_mtd)
