// normalkit: surface normals from the command line.
//
//   normalkit normals IN -o OUT [--weighting ...]   compute normals, write a mesh with them
//   normalkit info IN                               counts, bounds, attributes, topology checks
//
// Exit codes: 0 ok, 1 usage error, 2 input or I/O error. Messages go to stderr.
#include <cstdio>
#include <exception>
#include <string>
#include <string_view>

#include "commands.hpp"
#include "normalkit/error.hpp"

namespace {

// The first word that is not an option must name a subcommand (the app itself takes no option
// with a value). CLI11 would say "The following arguments were not expected: frob", or "A
// subcommand is required" when options follow; this names the word and the commands there are.
bool check_subcommand(CLI::App& app, int argc, char** argv) {
  for (int k = 1; k < argc; ++k) {
    const std::string_view word = argv[k];
    if (word.starts_with('-')) continue;
    std::string names;
    bool known = false;
    for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
      known = known || sub->get_name() == word;
      names += (names.empty() ? "" : ", ") + sub->get_name();
    }
    if (known) return true;
    std::fprintf(stderr, "error: unknown command '%s' (the commands are %s; see normalkit --help)\n", argv[k],
                 names.c_str());
    return false;
  }
  return true;
}

// Parses and runs one subcommand; returns the exit code. Errors of the run are caught here and
// named; main catches what could escape from setting up the parser.
int run(int argc, char** argv) {
  CLI::App app{"normalkit: surface normals for meshes", "normalkit"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "normalkit 0.1.0");
  nk::cli::Command normals = nk::cli::add_normals_command(app);
  nk::cli::Command info = nk::cli::add_info_command(app);
  if (!check_subcommand(app, argc, argv)) return 1;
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

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "error: %s\n", error.what());
  } catch (...) {
    std::fprintf(stderr, "error: unexpected exception\n");
  }
  return 2;
}
