// Helpers shared by the test programs: real data from ../shared/data, small meshes, tolerances.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "normalkit/mesh.hpp"

namespace nk::test {

// Absolute path of a file under ../shared/data ("meshes/bunny00.off").
std::filesystem::path shared_data(const std::string& relative);
bool have_shared_data();

// Angle between two vectors in degrees (0 when both are zero).
double angle_degrees(const Vec3& a, const Vec3& b);

// The message of the nk::Error that `action` throws, or "(no error)" when it throws none.
std::string error_of(const std::function<void()>& action);

// A fresh empty folder under the build tree's temp area, removed by the caller if wanted.
std::filesystem::path temp_dir(const std::string& name);

}  // namespace nk::test

// Skips the current test with a clear message when the shared data file is missing.
#define NK_REQUIRE_DATA(relative)                                                          \
  do {                                                                                     \
    if (!std::filesystem::exists(::nk::test::shared_data(relative)))                       \
      GTEST_SKIP() << "shared test data not found: " << ::nk::test::shared_data(relative)  \
                   << " (tests read real meshes from ../shared/data beside the checkout)"; \
  } while (0)
