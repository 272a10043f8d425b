# The calibration store: A/B slots and the factory and maintenance-key regions on hal::Flash.
target_sources(zenith_firmware PRIVATE calibration_store.cpp)
