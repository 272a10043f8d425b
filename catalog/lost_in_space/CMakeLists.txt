#Lost - in - space identification(pattern database reader and solver) : part of zenith_catalog.
target_sources(zenith_catalog PRIVATE lost_in_space.cpp pattern_database.cpp)
