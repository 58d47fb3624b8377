// The subcommands of the normalkit CLI. Each registers its flags on the CLI11 app and returns
// the function that runs it; main.cpp maps outcomes to exit codes (0 ok, 1 usage, 2 input/IO).
#pragma once

#include <functional>

#include <CLI/CLI.hpp>

namespace nk::cli {

using Command = std::function<void()>;

Command add_normals_command(CLI::App& app);
Command add_info_command(CLI::App& app);

}  // namespace nk::cli
