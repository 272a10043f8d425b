# libFuzzer targets for the parsers of outside input (clang only, ZENITH_BUILD_FUZZERS=ON;
# tools/fuzz.sh builds and runs them). The protocol sources are compiled into the fuzzers
# themselves so that libFuzzer's coverage instrumentation and the sanitizers cover them.
file(GLOB zenith_fuzz_protocol_sources CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/firmware/protocol/*.cpp)
set(zenith_fuzz_sanitizers -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)

add_custom_target(zenith_fuzzers)
foreach(fuzzer nmea_fuzzer command_fuzzer)
  add_executable(${fuzzer} ${fuzzer}.cpp ${zenith_fuzz_protocol_sources})
  target_link_libraries(${fuzzer} PRIVATE zenith_common zenith_core_flags)
  target_compile_options(${fuzzer} PRIVATE ${zenith_fuzz_sanitizers} -g -O1)
  target_link_options(${fuzzer} PRIVATE ${zenith_fuzz_sanitizers})
  add_dependencies(zenith_fuzzers ${fuzzer})
endforeach()
