# tools_tests: every *_test.cpp here. CLI tests run the built `zenith` program (path in
# ZENITH_CLI) against the default catalog of the build tree.
file(GLOB tools_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
if(tools_test_sources)
  zenith_add_test_binary(tools_tests SOURCES ${tools_test_sources}
    LIBS zenith_firmware nlohmann_json::nlohmann_json)
  add_dependencies(tools_tests zenith zenith_catalog_default)
  target_compile_definitions(tools_tests PRIVATE ZENITH_CLI="$<TARGET_FILE:zenith>")
  # The console tests run zenithd too (under the emulator in cross builds; words joined by '|').
  if(TARGET zenithd)
    string(REPLACE ";" "|" zenithd_emulator "${CMAKE_CROSSCOMPILING_EMULATOR}")
    target_compile_definitions(tools_tests PRIVATE ZENITHD_PATH="$<TARGET_FILE:zenithd>"
      ZENITHD_EMULATOR="${zenithd_emulator}")
    add_dependencies(tools_tests zenithd)
  endif()
endif()
add_test(NAME tools.cli_end_to_end
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_end_to_end.sh $<TARGET_FILE:zenith>)
set_tests_properties(tools.cli_end_to_end PROPERTIES TIMEOUT 900)
# The calibration report rendered by headless Chromium (exit 77: chromium absent, skipped). Its
# report.html and report.png stay in report_chromium/ of the build tree for a person to look at.
add_test(NAME tools.report_chromium
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/report_chromium.sh $<TARGET_FILE:zenith>
    ${CMAKE_CURRENT_BINARY_DIR}/report_chromium)
set_tests_properties(tools.report_chromium PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
# Lost in space through the CLI: needs the default pattern database beside the catalog.
add_test(NAME tools.cli_lost_in_space
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_lost_in_space.sh $<TARGET_FILE:zenith>)
set_tests_properties(tools.cli_lost_in_space PROPERTIES TIMEOUT 900)
# The independent simulator's regression frames (tests/data/regression-2026-12): the consistency
# gate refuses false9's false identification (or it is answered correctly), blends leave blend0
# and blend2 within 30" of the truth heading; errors printed.
add_test(NAME tools.regression_2026_12
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/regression_2026_12.sh $<TARGET_FILE:zenith>)
set_tests_properties(tools.regression_2026_12 PROPERTIES TIMEOUT 900)
