target_sources(zenith_firmware PRIVATE centroid.cpp)
