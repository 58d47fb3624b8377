// What `normalkit normals` reads to know where a surface is sharp and how to weight it: the
// --weighted-normal spec and the small text files of --sharp-edges, --flat-faces and
// --face-strength.
//
// The files share one syntax: one item per line, fields separated by blanks, '#' starts a
// comment, blank lines are skipped; indices are 0-based. A malformed line is an nk::Error
// "FILE:LINE: ..." (exit 2), and so is an index out of range for the mesh, checked once the mesh
// is read. A malformed spec throws std::invalid_argument, which CLI11 reports as a usage error.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "normalkit/corners.hpp"
#include "normalkit/weld.hpp"

namespace nk::cli {

// --weighted-normal mode=...,weight=N,threshold=X,keep-sharp,face-influence
struct WeightedNormalSpec {
  WeightedNormalOptions options;
  bool face_influence = false;  // needs --face-strength for the strengths
};
WeightedNormalSpec parse_weighted_normal(const std::string& spec);
const char* to_string(WeightedNormalMode mode);

// --sharp-edges FILE: "a b" per line, two vertex indices.
struct ListedEdge {
  std::array<std::uint32_t, 2> edge;
  std::size_t line;
};
std::vector<ListedEdge> read_sharp_edges(const std::string& path);
// Checks the listed indices against the mesh as read; with a weld, maps them to welded vertices
// (pairs that collapse into one vertex are dropped).
std::vector<std::array<std::uint32_t, 2>> resolve_sharp_edges(const std::vector<ListedEdge>& listed,
                                                              const std::string& path, std::size_t vertex_count,
                                                              const Weld* weld);

// --flat-faces FILE: one face index per line (a face listed twice is flat once).
// --face-strength FILE: "FACE STRENGTH" per line, STRENGTH weak, medium or strong (Blender's
// Set Strength values 0, 1, 2); each face at most once, unlisted faces are medium.
struct ListedFace {
  std::uint32_t face;
  std::uint8_t value;  // 1 for a flat face; the strength
  std::size_t line;
};
std::vector<ListedFace> read_flat_faces(const std::string& path);
std::vector<ListedFace> read_face_strengths(const std::string& path);
// One entry per face: `unlisted` for faces not in the list, the listed value for the others.
// Checks the faces against the mesh (FILE:LINE naming the first out of range).
std::vector<std::uint8_t> per_face_values(const std::vector<ListedFace>& listed, const std::string& path,
                                          std::size_t face_count, std::uint8_t unlisted);

}  // namespace nk::cli
