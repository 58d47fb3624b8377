// The readers of sharp_inputs.hpp: the --weighted-normal spec and the per-line list files.
#include "sharp_inputs.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <string_view>
#include <unordered_map>

#include <fmt/format.h>

#include "normalkit/error.hpp"

namespace nk::cli {
namespace {

std::optional<std::uint32_t> parse_index(std::string_view token) {
  std::uint32_t value = 0;
  const auto [rest, error] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (error != std::errc() || rest != token.data() + token.size()) return std::nullopt;
  return value;
}

std::vector<std::string_view> split_words(std::string_view text) {
  std::vector<std::string_view> words;
  std::size_t k = 0;
  while (k < text.size()) {
    while (k < text.size() && std::isspace(static_cast<unsigned char>(text[k]))) ++k;
    const std::size_t start = k;
    while (k < text.size() && !std::isspace(static_cast<unsigned char>(text[k]))) ++k;
    if (k > start) words.push_back(text.substr(start, k - start));
  }
  return words;
}

// Calls read_line(words, content, line number) for each line with words ('#' comments cut off).
template <typename ReadLine>
void for_each_listed_line(const std::string& path, const char* what, const ReadLine& read_line) {
  std::ifstream file(path);
  if (!file) throw Error(path + ": cannot open the " + what);
  std::string line;
  for (std::size_t number = 1; std::getline(file, line); ++number) {
    const std::string_view content = std::string_view(line).substr(0, line.find('#'));
    const std::vector<std::string_view> words = split_words(content);
    if (!words.empty()) read_line(words, std::string(content), number);
  }
}

}  // namespace

// --- --weighted-normal mode=...,weight=N,threshold=X,keep-sharp,face-influence ---------------

WeightedNormalSpec parse_weighted_normal(const std::string& spec) {
  WeightedNormalSpec parsed;
  WeightedNormalOptions& options = parsed.options;
  std::vector<std::string> seen;
  std::size_t begin = 0;
  while (begin <= spec.size()) {
    const std::size_t end = std::min(spec.find(',', begin), spec.size());
    const std::string item = spec.substr(begin, end - begin);
    begin = end + 1;
    const std::size_t equals = item.find('=');
    const std::string key = item.substr(0, equals), value = equals == std::string::npos ? "" : item.substr(equals + 1);
    if (key.empty()) throw std::invalid_argument("empty item in '" + spec + "'");
    if (std::find(seen.begin(), seen.end(), key) != seen.end()) throw std::invalid_argument(key + " given twice");
    seen.push_back(key);
    const bool has_value = equals != std::string::npos;
    if (key == "keep-sharp" && !has_value) {
      options.keep_sharp = true;
    } else if (key == "face-influence" && !has_value) {
      parsed.face_influence = true;
    } else if (key == "mode" && has_value) {
      if (value == "face-area")
        options.mode = WeightedNormalMode::FaceArea;
      else if (value == "corner-angle")
        options.mode = WeightedNormalMode::CornerAngle;
      else if (value == "face-area-angle")
        options.mode = WeightedNormalMode::FaceAreaAndAngle;
      else
        throw std::invalid_argument("mode must be face-area, corner-angle or face-area-angle, not '" + value + "'");
    } else if (key == "weight" && has_value) {
      int weight = 0;
      const auto [rest, error] = std::from_chars(value.data(), value.data() + value.size(), weight);
      if (error != std::errc() || rest != value.data() + value.size() || weight < 1 || weight > 100)
        throw std::invalid_argument("weight must be an integer in 1..100, not '" + value + "'");
      options.weight = weight;
    } else if (key == "threshold" && has_value) {
      float threshold = 0;
      const auto [rest, error] = std::from_chars(value.data(), value.data() + value.size(), threshold);
      if (error != std::errc() || rest != value.data() + value.size() || !(threshold >= 0) || !std::isfinite(threshold))
        throw std::invalid_argument("threshold must be a number >= 0, not '" + value + "'");
      options.threshold = threshold;
    } else {
      throw std::invalid_argument(
          "unknown item '" + item +
          "' (expected mode=face-area|corner-angle|face-area-angle, weight=N, threshold=X, keep-sharp, "
          "face-influence)");
    }
  }
  return parsed;
}

const char* to_string(WeightedNormalMode mode) {
  switch (mode) {
    case WeightedNormalMode::FaceArea: return "face-area";
    case WeightedNormalMode::CornerAngle: return "corner-angle";
    case WeightedNormalMode::FaceAreaAndAngle: return "face-area-angle";
  }
  return "?";
}

// --- --sharp-edges ---------------------------------------------------------------------------

std::vector<ListedEdge> read_sharp_edges(const std::string& path) {
  std::vector<ListedEdge> edges;
  for_each_listed_line(path, "sharp edge list", [&](const auto& words, const std::string& content, std::size_t line) {
    const auto a = words.size() == 2 ? parse_index(words[0]) : std::nullopt;
    const auto b = words.size() == 2 ? parse_index(words[1]) : std::nullopt;
    if (!a || !b)
      throw Error(fmt::format("{}:{}: expected two vertex indices (0-based) separated by space, found '{}'", path, line,
                              content));
    if (*a == *b)
      throw Error(fmt::format("{}:{}: an edge needs two different vertices, found {} {}", path, line, *a, *b));
    edges.push_back({{*a, *b}, line});
  });
  return edges;
}

std::vector<std::array<std::uint32_t, 2>> resolve_sharp_edges(const std::vector<ListedEdge>& listed,
                                                              const std::string& path, std::size_t vertex_count,
                                                              const Weld* weld) {
  std::vector<std::array<std::uint32_t, 2>> edges;
  for (const ListedEdge& e : listed) {
    for (const std::uint32_t v : e.edge)
      if (v >= vertex_count)
        throw Error(
            fmt::format("{}:{}: vertex {} is out of range: the mesh has {} vertices", path, e.line, v, vertex_count));
    std::array<std::uint32_t, 2> edge = e.edge;
    if (weld) edge = {weld->remap[edge[0]], weld->remap[edge[1]]};
    if (edge[0] != edge[1]) edges.push_back(edge);
  }
  return edges;
}

// --- --flat-faces and --face-strength --------------------------------------------------------

std::vector<ListedFace> read_flat_faces(const std::string& path) {
  std::vector<ListedFace> faces;
  for_each_listed_line(path, "flat face list", [&](const auto& words, const std::string& content, std::size_t line) {
    const auto face = words.size() == 1 ? parse_index(words[0]) : std::nullopt;
    if (!face) throw Error(fmt::format("{}:{}: expected one face index (0-based), found '{}'", path, line, content));
    faces.push_back({*face, 1, line});
  });
  return faces;
}

std::vector<ListedFace> read_face_strengths(const std::string& path) {
  std::vector<ListedFace> faces;
  std::unordered_map<std::uint32_t, std::size_t> line_of_face;  // to find a face listed twice
  for_each_listed_line(
      path, "face strength list", [&](const auto& words, const std::string& content, std::size_t line) {
        const auto face = words.size() == 2 ? parse_index(words[0]) : std::nullopt;
        std::optional<std::uint8_t> strength;
        if (words.size() == 2) {
          if (words[1] == "weak") strength = 0;
          if (words[1] == "medium") strength = 1;
          if (words[1] == "strong") strength = 2;
        }
        if (!face || !strength)
          throw Error(fmt::format("{}:{}: expected a face index (0-based) and weak, medium or strong, found '{}'", path,
                                  line, content));
        const auto [first, added] = line_of_face.try_emplace(*face, line);
        if (!added)
          throw Error(
              fmt::format("{}:{}: face {} is listed twice (first on line {})", path, line, *face, first->second));
        faces.push_back({*face, *strength, line});
      });
  return faces;
}

std::vector<std::uint8_t> per_face_values(const std::vector<ListedFace>& listed, const std::string& path,
                                          std::size_t face_count, std::uint8_t unlisted) {
  std::vector<std::uint8_t> values(face_count, unlisted);
  for (const ListedFace& f : listed) {
    if (f.face >= face_count)
      throw Error(
          fmt::format("{}:{}: face {} is out of range: the mesh has {} faces", path, f.line, f.face, face_count));
    values[f.face] = f.value;
  }
  return values;
}

}  // namespace nk::cli
