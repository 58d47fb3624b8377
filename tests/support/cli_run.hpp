// Running the normalkit CLI from a test: its exit code and everything it printed.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace nk::test {

struct CliRun {
  int exit_code = -1;
  std::string out;  // stdout and stderr, merged
};

// Runs `normalkit ARGUMENTS` (the binary the build made, NK_CLI) through the shell.
inline CliRun run_cli(const std::string& arguments) {
  const std::string command = std::string(NK_CLI) + " " + arguments + " 2>&1";
  CliRun run;
  std::FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) return run;
  std::array<char, 4096> buffer{};
  std::size_t got = 0;
  while ((got = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) run.out.append(buffer.data(), got);
  const int status = ::pclose(pipe);
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return run;
}

inline void write_text(const std::filesystem::path& path, const std::string& text) { std::ofstream(path) << text; }

}  // namespace nk::test
