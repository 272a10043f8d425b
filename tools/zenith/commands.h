// The command groups of the `zenith` host CLI. Each group is one source file with one
// register_<group>_command(CLI::App&) that adds its subcommand and callbacks; main.cpp calls
// them all. Commands report failures by throwing std::runtime_error (caught in main).
#pragma once

#include <CLI/CLI.hpp>

namespace zenith::tools {

// `zenith catalog build|info|cone` (catalog_command.cpp).
void register_catalog_command(CLI::App& app);

// `zenith simulate` (simulate_command.cpp).
void register_simulate_command(CLI::App& app);

// `zenith calibrate` (calibrate_command.cpp).
void register_calibrate_command(CLI::App& app);

// `zenith attitude` (attitude_command.cpp).
void register_attitude_command(CLI::App& app);

// `zenith dark` (dark_command.cpp).
void register_dark_command(CLI::App& app);

// `zenith patterns build` (patterns_command.cpp).
void register_patterns_command(CLI::App& app);

// `zenith report` (report/report_command.cpp).
void register_report_command(CLI::App& app);

// `zenith console` and `zenith pty-pair` (console_command.cpp).
void register_console_command(CLI::App& app);

}  // namespace zenith::tools
