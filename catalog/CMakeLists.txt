# zenith_catalog: the on-board star catalog, observed places (ERFA), star identification.
add_library(zenith_catalog INTERFACE)
target_link_libraries(zenith_catalog INTERFACE zenith_calib)
