#include "test_support.hpp"

#include <unistd.h>

#include <cmath>

#include "normalkit/error.hpp"

namespace nk::test {

std::filesystem::path shared_data(const std::string& relative) {
  return std::filesystem::path(NK_SHARED_DATA) / relative;
}
bool have_shared_data() { return std::filesystem::exists(NK_SHARED_DATA); }

std::string error_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const Error& error) {
    return error.what();
  }
  return "(no error)";
}

double angle_degrees(const Vec3& a, const Vec3& b) {
  const double cx = double(a.y) * b.z - double(a.z) * b.y;
  const double cy = double(a.z) * b.x - double(a.x) * b.z;
  const double cz = double(a.x) * b.y - double(a.y) * b.x;
  const double dot = double(a.x) * b.x + double(a.y) * b.y + double(a.z) * b.z;
  return std::atan2(std::sqrt(cx * cx + cy * cy + cz * cz), dot) * 180.0 / M_PI;
}

std::filesystem::path temp_dir(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / ("normalkit-test-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace nk::test
