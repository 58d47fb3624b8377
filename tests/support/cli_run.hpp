// Running the normalkit CLI from a test: its exit code and everything it printed.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <gtest/gtest.h>

#include "test_support.hpp"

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

// The unit cube, counter-clockwise seen from outside, as OBJ text: its vertices, its quads.
inline constexpr const char* cube_vertices = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n";
inline constexpr const char* cube_quads = "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";

inline void write_text(const std::filesystem::path& path, const std::string& text) { std::ofstream(path) << text; }

inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// A CLI test with a temporary folder of its own (temp_dir(name), removed after each test), and
// `normalkit normals` run on files in it.
class CliFilesTest : public ::testing::Test {
 protected:
  explicit CliFilesTest(const std::string& name) : dir(temp_dir(name)) {}
  void TearDown() override { std::filesystem::remove_all(dir); }
  std::string path(const std::string& name) const { return (dir / name).string(); }
  CliRun normals(const std::string& input, const std::string& output, const std::string& flags = "") const {
    return run_cli("normals " + path(input) + " -o " + path(output) + " " + flags);
  }
  std::filesystem::path dir;
};

}  // namespace nk::test
