// The names the CLI and documentation use for each Weighting.
#include <array>
#include <string>
#include <utility>

#include "normalkit/error.hpp"
#include "normalkit/normals.hpp"

namespace nk {
namespace {

constexpr std::array<std::pair<Weighting, const char*>, 7> names = {{
    {Weighting::Uniform, "uniform"},
    {Weighting::Angle, "angle"},
    {Weighting::Area, "area"},
    {Weighting::Max, "max"},
    {Weighting::InverseEdgeLength, "inv-edge"},
    {Weighting::InverseSqrtEdgeLength, "inv-sqrt-edge"},
    {Weighting::AreaAngle, "area-angle"},
}};

}  // namespace

const char* to_string(Weighting weighting) {
  for (const auto& [w, name] : names)
    if (w == weighting) return name;
  return "unknown";
}

Weighting parse_weighting(std::string_view name) {
  for (const auto& [w, known] : names)
    if (name == known) return w;
  std::string list;
  for (const auto& [w, known] : names) list += std::string(list.empty() ? "" : ", ") + known;
  throw Error("unknown weighting '" + std::string(name) + "' (expected one of " + list + ")");
}

}  // namespace nk
