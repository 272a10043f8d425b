# zenith_catalog: the on-board star catalog reader, cone search and observed places (ERFA).
# Star identification adds its sources to this target (target_sources or add_subdirectory).
# The bare-metal core build (ZENITH_CORE_ONLY) has no ERFA: it takes the reader, the cone search
# and star identification, not the observed places.
add_library(zenith_catalog STATIC)
target_sources(zenith_catalog PRIVATE catalog.cpp)
zenith_core_library(zenith_catalog)
target_link_libraries(zenith_catalog PUBLIC zenith_calib)
if(NOT ZENITH_CORE_ONLY)
  target_sources(zenith_catalog PRIVATE astrometry.cpp)
  target_link_libraries(zenith_catalog PUBLIC PkgConfig::ERFA)
endif()
add_subdirectory(identification)
add_subdirectory(lost_in_space)
