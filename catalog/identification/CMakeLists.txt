# Star identification with a prior, and tracking: part of zenith_catalog.
target_sources(zenith_catalog PRIVATE
  attitude_fit.cpp
  pair_index.cpp
  sky_grid.cpp
  star_identifier.cpp
)
