# zenith_catalog: the on-board star catalog reader, cone search and observed places (ERFA).
# Star identification adds its sources to this target (target_sources or add_subdirectory).
add_library(zenith_catalog STATIC)
target_sources(zenith_catalog PRIVATE
  astrometry.cpp
  catalog.cpp
)
zenith_core_library(zenith_catalog)
target_link_libraries(zenith_catalog PUBLIC zenith_calib PkgConfig::ERFA)
add_subdirectory(identification)
add_subdirectory(lost_in_space)
