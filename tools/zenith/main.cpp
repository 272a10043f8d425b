// zenith: the host command-line tool (catalog, and later calibrate, attitude, simulate).
#include <cstdio>
#include <exception>

#include "tools/zenith/commands.h"

int main(int argc, char** argv) {
  CLI::App app{"Zenith star sensor host tool"};
  app.require_subcommand(1);
  zenith::tools::register_catalog_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "zenith: %s\n", e.what());
    return 1;
  }
  return 0;
}
