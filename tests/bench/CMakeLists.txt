# zenith_bench: the one Google Benchmark binary. Each module contributes bench_<module>.cpp.
file(GLOB zenith_bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
if(zenith_bench_sources)
  add_executable(zenith_bench ${zenith_bench_sources})
  target_link_libraries(zenith_bench PRIVATE zenith_common benchmark::benchmark benchmark::benchmark_main
    zenith_firmware zenith_catalog zenith_calib)
  if(TARGET zenith_catalog_default)
    add_dependencies(zenith_bench zenith_catalog_default)
  endif()
endif()
