// Checking SharpFeatures once, at the API boundary, and preparing them for the fan pass.
#include "smooth_fans.hpp"

#include <cmath>
#include <numbers>
#include <string>

#include "normalkit/error.hpp"
#include "vertex_attributes.hpp"

namespace nk::detail {

SharpRules prepare_sharp_rules(const SharpFeatures& sharp, const Topology& topology) {
  return prepare_sharp_rules(sharp, topology.face_count(), topology.vertex_count(), topology.canonical());
}

SharpRules prepare_sharp_rules(const SharpFeatures& sharp, std::size_t faces, std::size_t vertices,
                               std::span<const std::uint32_t> canonical) {
  SharpRules rules;
  require_per_face(sharp.smoothing_groups.size(), faces, "smoothing_groups");
  require_per_face(sharp.flat_faces.size(), faces, "flat_faces");
  rules.smoothing_groups = sharp.smoothing_groups;
  rules.flat_faces = sharp.flat_faces;
  rules.sharp_non_manifold = sharp.sharp_non_manifold;

  if (sharp.crease_angle_degrees) {
    const float degrees = *sharp.crease_angle_degrees;
    if (!std::isfinite(degrees) || degrees < 0)
      throw Error("crease angle must be a finite number of degrees >= 0, but is " + std::to_string(degrees));
    // At 180 or more no angle between two normals exceeds the threshold: the rule is off.
    const double limit = double(degrees) + crease_tolerance_degrees;
    if (limit < 180) {
      const double radians = limit * std::numbers::pi / 180;
      rules.crease = true;
      rules.crease_cos = float(std::cos(radians));
      rules.crease_sin = float(std::sin(radians));
      rules.crease_cos2 = rules.crease_cos * rules.crease_cos;
    }
  }

  rules.listed.reserve(sharp.sharp_edges.size());
  for (std::size_t e = 0; e < sharp.sharp_edges.size(); ++e) {
    auto [a, b] = sharp.sharp_edges[e];
    if (a >= vertices || b >= vertices)
      throw Error("sharp edge " + std::to_string(e) + " is {" + std::to_string(a) + ", " + std::to_string(b) +
                  "}, but there are " + std::to_string(vertices) + " vertices");
    if (!canonical.empty()) a = canonical[a], b = canonical[b];
    rules.listed.push_back(edge_key(a, b));
  }
  std::sort(rules.listed.begin(), rules.listed.end());
  rules.listed.erase(std::unique(rules.listed.begin(), rules.listed.end()), rules.listed.end());
  return rules;
}

}  // namespace nk::detail
