# libFuzzer targets for the parsers of outside input: serial sentences, commands, flash
# contents (clang only, ZENITH_BUILD_FUZZERS=ON; tools/fuzz.sh builds and runs them). The sources
# under test are compiled into the fuzzers themselves so that libFuzzer's coverage
# instrumentation and the sanitizers cover them.
file(GLOB zenith_fuzz_protocol_sources CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/firmware/protocol/*.cpp)
set(zenith_fuzz_sanitizers -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)

add_custom_target(zenith_fuzzers)
set(nmea_fuzzer_sources ${zenith_fuzz_protocol_sources})
set(command_fuzzer_sources ${zenith_fuzz_protocol_sources})
set(store_fuzzer_sources ${PROJECT_SOURCE_DIR}/firmware/store/calibration_store.cpp
  ${PROJECT_SOURCE_DIR}/firmware/protocol/sha256.cpp ${PROJECT_SOURCE_DIR}/calib/crc32c.cpp)
foreach(fuzzer nmea_fuzzer command_fuzzer store_fuzzer)
  add_executable(${fuzzer} ${fuzzer}.cpp ${${fuzzer}_sources})
  target_link_libraries(${fuzzer} PRIVATE zenith_common zenith_core_flags)
  target_compile_options(${fuzzer} PRIVATE ${zenith_fuzz_sanitizers} -g -O1)
  target_link_options(${fuzzer} PRIVATE ${zenith_fuzz_sanitizers})
  add_dependencies(zenith_fuzzers ${fuzzer})
endforeach()
