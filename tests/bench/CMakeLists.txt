# zenith_bench: the one Google Benchmark binary. Each module contributes bench_<module>.cpp.
file(GLOB zenith_bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
if(zenith_bench_sources)
  add_executable(zenith_bench ${zenith_bench_sources})
  target_link_libraries(zenith_bench PRIVATE zenith_common benchmark::benchmark benchmark::benchmark_main
    zenith_firmware zenith_catalog zenith_calib)
  # bench_hal.cpp measures the hal backends: link every registered one.
  get_property(bench_hal_backends GLOBAL PROPERTY ZENITH_HAL_BACKENDS)
  target_link_libraries(zenith_bench PRIVATE ${bench_hal_backends})
  if(TARGET zenith_catalog_default)
    add_dependencies(zenith_bench zenith_catalog_default)
  endif()
endif()
if(TARGET zenith_bench AND TARGET zenith_catalog_default)
  get_target_property(zenith_bench_catalog zenith_catalog_default ZENITH_CATALOG_FILE)
  target_compile_definitions(zenith_bench PRIVATE ZENITH_CATALOG_FILE="${zenith_bench_catalog}")
endif()
