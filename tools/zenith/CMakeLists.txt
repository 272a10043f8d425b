# zenith: the host CLI. One source file per command group (catalog_command.cpp, ...), each
# registered in main.cpp with one register_<group>_command(app) call. The commands are a library
# (zenith_cli) so that host tools running many frames (tools/integrity) call the same code.
add_library(zenith_cli STATIC
  attitude_command.cpp
  calibrate_command.cpp
  calibration_json.cpp
  catalog_command.cpp
  cli_support.cpp
  console_command.cpp
  console/console_protocol.cpp
  console/device_link.cpp
  console/pty_pair.cpp
  dark_command.cpp
  simulate_command.cpp
  verdict_advice.cpp
  mapped_file.cpp
  patterns_command.cpp
  progress_line.cpp
  report/calibration_comparison.cpp
  report/calibration_report.cpp
  report/frame_image.cpp
  report/html_text.cpp
  report/report_command.cpp
  report/report_sections.cpp
  report/svg_figures.cpp
)
target_link_libraries(zenith_cli PUBLIC zenith_common zenith_catalog zenith_catalog_builder
  zenith_pattern_builder zenith_firmware zenith_hal_frame_file zenith_hal_frame_image zenith_hal_sim
  zenith_hal_serial_termios zenith_version
  CLI11::CLI11 nlohmann_json::nlohmann_json)
add_executable(zenith main.cpp)
target_link_libraries(zenith PRIVATE zenith_cli)
# Built into bin/ so that ../share/zenith/stars.zcat finds the default catalog in the build tree
# exactly as in the installed tree.
set_target_properties(zenith PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
add_dependencies(zenith zenith_catalog_default)
install(TARGETS zenith RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
