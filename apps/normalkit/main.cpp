// normalkit: surface normals from the command line.
//
//   normalkit normals IN -o OUT [--weighting ...]   compute normals, write a mesh with them
//   normalkit info IN                               counts, bounds, attributes, topology checks
//
// Exit codes: 0 ok, 1 usage error, 2 input or I/O error. Messages go to stderr.
#include <cstdio>
#include <exception>

#include "commands.hpp"
#include "normalkit/error.hpp"

int main(int argc, char** argv) {
  CLI::App app{"normalkit: surface normals for meshes", "normalkit"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "normalkit 0.1.0");
  std::vector<std::pair<CLI::App*, nk::cli::Command>> commands;
  nk::cli::Command normals = nk::cli::add_normals_command(app);
  nk::cli::Command info = nk::cli::add_info_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    const int code = app.exit(error);
    return code == 0 ? 0 : 1;
  }
  try {
    for (CLI::App* sub : app.get_subcommands()) {
      if (sub->get_name() == "normals") normals();
      if (sub->get_name() == "info") info();
    }
  } catch (const nk::Error& error) {
    std::fprintf(stderr, "error: %s\n", error.what());
    return 2;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "error: out of memory\n");
    return 2;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "error: %s\n", error.what());
    return 2;
  }
  return 0;
}
