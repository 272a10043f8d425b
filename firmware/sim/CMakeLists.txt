target_sources(zenith_firmware PRIVATE truth_camera.cpp sky_scene.cpp)
