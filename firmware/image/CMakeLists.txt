target_sources(zenith_firmware PRIVATE bayer_luminance.cpp centroid.cpp dark_frame.cpp dark_frame_map.cpp streak_detect.cpp)
