# tools_tests: every *_test.cpp here. CLI tests run the built `zenith` program (path in
# ZENITH_CLI) against the default catalog of the build tree.
file(GLOB tools_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
if(tools_test_sources)
  zenith_add_test_binary(tools_tests SOURCES ${tools_test_sources}
    LIBS zenith_firmware zenith_hal_frame_file zenith_cramer_rao nlohmann_json::nlohmann_json
    PkgConfig::LIBPNG)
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
# Frames the integrity campaign found (tests/data/integrity): refused or within 60" of the truth.
add_test(NAME tools.integrity_regression
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/integrity_regression.sh $<TARGET_FILE:zenith>)
# The whole-sky integrity campaign in small (tools/integrity.sh runs the full one): one truth
# camera calibrated by `zenith calibrate`, then random frames through the attitude command's
# code; fails on a false valid attitude (> 60") or refusals above 1 % of the frames with >= 15
# stars to V 9.5. Host only: rendering and lost-in-space cross-checks under qemu cost minutes.
# 300 frames in an optimised build; under the sanitizers 20 frames and 6 calibration frames (the
# same code, within the 20 s budget).
if(NOT CMAKE_CROSSCOMPILING)
  if(CMAKE_BUILD_TYPE STREQUAL "Release")
    set(integrity_frames 300)
    set(integrity_calibration_frames 12)
  else()
    set(integrity_frames 20)
    set(integrity_calibration_frames 6)
  endif()
  add_test(NAME tools.integrity_campaign
    COMMAND ${PROJECT_SOURCE_DIR}/tools/integrity/campaign.sh $<TARGET_FILE:zenith>
      $<TARGET_FILE:zenith_integrity> ${CMAKE_CURRENT_BINARY_DIR}/integrity_campaign
      ${integrity_frames} 1 7 --check)
  set_tests_properties(tools.integrity_campaign PROPERTIES TIMEOUT 900
    ENVIRONMENT INTEGRITY_CALIBRATION_FRAMES=${integrity_calibration_frames})
  add_dependencies(tools_tests zenith_integrity)
endif()
# Real frames (tests/data/real/tetra3): each solved lost in space with the camera's optics file
# and its own pattern database (nominal focal length; 5 % off: tools/realsky.sh --focal-scale), against
# astrometry.net's solutions committed in solve_field.tsv (tools/realsky.sh --solve-field
# regenerates them where solve-field is installed): 8/8 solved, boresight within 10", roll 60".
if(NOT CMAKE_CROSSCOMPILING)
  foreach(scale 1)
    add_test(NAME tools.realsky_tetra3_f${scale}
      COMMAND ${PROJECT_SOURCE_DIR}/tools/realsky.sh --zenith $<TARGET_FILE:zenith>
        --work ${CMAKE_CURRENT_BINARY_DIR}/realsky_f${scale} --focal-scale ${scale} --check)
    set_tests_properties(tools.realsky_tetra3_f${scale} PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
  endforeach()
endif()
# Prior search with the tetra3 camera's optics alone (no calibration): every real frame
# identified around a prior 0.5 deg off, boresight within 10" of solve-field's (exit 77: no
# astropy, skipped).
if(NOT CMAKE_CROSSCOMPILING)
  add_test(NAME tools.cli_prior_tetra3
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_prior_tetra3.sh $<TARGET_FILE:zenith>)
  set_tests_properties(tools.cli_prior_tetra3 PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
endif()
# README.md's "Use your own camera": its four commands as written there, on two tetra3 frames.
if(NOT CMAKE_CROSSCOMPILING)
  add_test(NAME tools.readme_own_camera
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/readme_own_camera.sh $<TARGET_FILE:zenith>)
  set_tests_properties(tools.readme_own_camera PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
endif()
