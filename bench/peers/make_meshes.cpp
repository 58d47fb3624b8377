// make_meshes: the one set of meshes every side-by-side program reads.
//
//   nk_peer_meshes OUT_DIR SCAN.off
//
// Writes OUT_DIR/NAME.raw (harness.hpp) for
//   sphere-1.3M, sphere-5.2M, sphere-21M   icospheres of 1.3, 5.2 and 21 M triangles
//                                          (nk::icosphere 8, 9, 10): smooth, regular, vertices in
//                                          order of first use, as a mesh optimiser leaves assets;
//   sphere-5.2M-shuffled                   the same vertices randomly renumbered: every corner
//                                          is a cache miss, the worst case for memory traffic;
//   SCAN-5.7M (or whatever size it reaches) a real scan, 1-to-4 subdivided until it has at least
//                                          5 M triangles: irregular triangles of real data at the
//                                          size of the spheres;
// and, for the file-to-file comparison, sphere-5.2M and sphere-1.3M (what --quick uses) as
//   .ply   binary little endian, float x y z and uchar/int triangle lists (write_ply below);
//   .obj   v and f lines only;
//   .glb   one primitive: POSITION and UNSIGNED_INT indices;
// all without normals, so that every program starts from the same positions and faces and
// none can pass normals through instead of computing them. A file that already exists is kept
// (the sphere of 21 M triangles takes a while to make): delete it, or the folder, to start over.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <unordered_map>

#include "harness.hpp"
#include "normalkit/generate.hpp"
#include "normalkit/io.hpp"

namespace {

namespace fs = std::filesystem;

// "1.3M", "5.2M", "21M": a name that says the size.
std::string size_label(std::size_t triangles) {
  const double millions = double(triangles) / 1e6;
  char text[32];
  std::snprintf(text, sizeof text, millions < 10 ? "%.1fM" : "%.0fM", millions);
  return text;
}

bench::RawMesh from_nk(const nk::Mesh& mesh, const std::string& name) {
  bench::RawMesh raw;
  raw.name = name;
  raw.positions.reserve(3 * mesh.positions.size());
  for (const nk::Vec3& p : mesh.positions) raw.positions.insert(raw.positions.end(), {p.x, p.y, p.z});
  raw.indices = mesh.indices;
  return raw;
}

// A minimal OFF reader: "OFF", counts, one vertex per line (extra values such as colours
// ignored), faces as "n i0 i1 ...", polygons split into fans. '#' starts a comment. Enough for
// the scans in shared/data; the library's own reader (nk::read_mesh) is tested elsewhere and
// need not exist for the benchmarks to run.
bench::RawMesh read_off(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::string line;
  auto next_line = [&](std::istringstream& fields) {
    while (std::getline(in, line)) {
      const auto hash = line.find('#');
      if (hash != std::string::npos) line.erase(hash);
      if (line.find_first_not_of(" \t\r") != std::string::npos) {
        fields = std::istringstream(line);
        return;
      }
    }
    throw std::runtime_error(path + ": ends early");
  };
  std::istringstream fields;
  next_line(fields);
  std::string keyword;
  fields >> keyword;
  if (keyword != "OFF") throw std::runtime_error(path + ": not an OFF file");
  std::size_t vertices = 0, faces = 0;
  if (!(fields >> vertices >> faces)) {
    next_line(fields);
    fields >> vertices >> faces;
  }
  bench::RawMesh mesh;
  for (std::size_t v = 0; v < vertices; ++v) {
    next_line(fields);
    float x, y, z;
    if (!(fields >> x >> y >> z)) throw std::runtime_error(path + ": bad vertex " + std::to_string(v));
    mesh.positions.insert(mesh.positions.end(), {x, y, z});
  }
  for (std::size_t f = 0; f < faces; ++f) {
    next_line(fields);
    std::size_t n = 0;
    fields >> n;
    std::vector<std::uint32_t> corners(n);
    for (auto& c : corners) fields >> c;
    if (!fields || n < 3) throw std::runtime_error(path + ": bad face " + std::to_string(f));
    for (std::size_t k = 1; k + 1 < n; ++k)
      mesh.indices.insert(mesh.indices.end(), {corners[0], corners[k], corners[k + 1]});
  }
  return mesh;
}

// 1-to-4 midpoint subdivision: each triangle (a b c) becomes (a ab ca) (b bc ab) (c ca bc)
// (ab bc ca), with one new vertex per edge, flat (not smoothed: the shape stays the scan's).
// New vertices follow the old ones in the order the faces first reach them, and the four
// children of a face are consecutive, so the layout stays as local as the scan's own.
bench::RawMesh subdivide(const bench::RawMesh& mesh) {
  bench::RawMesh out;
  out.name = mesh.name;
  out.positions = mesh.positions;
  out.indices.reserve(4 * mesh.indices.size());
  std::unordered_map<std::uint64_t, std::uint32_t> midpoints;
  midpoints.reserve(mesh.indices.size());
  auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
    const std::uint64_t key = (std::uint64_t(std::min(a, b)) << 32) | std::max(a, b);
    const auto [it, inserted] = midpoints.try_emplace(key, std::uint32_t(out.vertex_count()));
    if (inserted) {
      for (int i = 0; i < 3; ++i) {
        out.positions.push_back(float(0.5 * (double(mesh.positions[3 * a + i]) + double(mesh.positions[3 * b + i]))));
      }
    }
    return it->second;
  };
  for (std::size_t f = 0; f < mesh.triangle_count(); ++f) {
    const std::uint32_t a = mesh.indices[3 * f], b = mesh.indices[3 * f + 1], c = mesh.indices[3 * f + 2];
    const std::uint32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
    out.indices.insert(out.indices.end(), {a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca});
  }
  return out;
}

// Binary little-endian PLY with float positions and int triangle lists: what scanners and
// MeshLab write, and what Open3D and normalkit both read.
void write_ply(const std::string& path, const bench::RawMesh& mesh) {
  std::ofstream out(path, std::ios::binary);
  out << "ply\nformat binary_little_endian 1.0\ncomment made by normalkit bench/peers/make_meshes\n"
      << "element vertex " << mesh.vertex_count() << "\nproperty float x\nproperty float y\nproperty float z\n"
      << "element face " << mesh.triangle_count() << "\nproperty list uchar int vertex_indices\nend_header\n";
  out.write(reinterpret_cast<const char*>(mesh.positions.data()), std::streamsize(4 * mesh.positions.size()));
  std::vector<char> faces(13 * mesh.triangle_count());
  for (std::size_t f = 0; f < mesh.triangle_count(); ++f) {
    faces[13 * f] = 3;
    std::memcpy(&faces[13 * f + 1], &mesh.indices[3 * f], 12);
  }
  out.write(faces.data(), std::streamsize(faces.size()));
  if (!out) throw std::runtime_error("cannot write " + path);
}

}  // namespace

int main(int argc, char** argv) try {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s OUT_DIR SCAN.off\n", argv[0]);
    return 1;
  }
  const fs::path dir = argv[1];
  fs::create_directories(dir);
  auto made = [&](const std::string& name) { return fs::exists(dir / (name + ".raw")); };
  auto save = [&](const bench::RawMesh& mesh) {
    write_raw((dir / (mesh.name + ".raw")).string(), mesh);
    std::fprintf(stderr, "make_meshes: %s: %zu vertices, %zu triangles\n", mesh.name.c_str(), mesh.vertex_count(),
                 mesh.triangle_count());
  };

  // The file-to-file inputs: the 5.2 M sphere for the full run, the 1.3 M one for --quick.
  const char* const file_formats[] = {".ply", ".obj", ".glb"};
  for (int level : {8, 9, 10}) {
    const std::string name = "sphere-" + size_label(20u << (2 * level));
    const bool need_shuffled = level == 9 && !made(name + "-shuffled");
    std::vector<std::string> need_files;
    if (level == 8 || level == 9) {
      for (const char* extension : file_formats) {
        if (!fs::exists(dir / (name + extension))) need_files.push_back(extension);
      }
    }
    if (made(name) && !need_shuffled && need_files.empty()) continue;
    nk::Mesh sphere = nk::icosphere(level);
    if (!made(name)) save(from_nk(sphere, name));
    if (need_shuffled) save(from_nk(nk::shuffle_vertices(sphere, 20240601), name + "-shuffled"));
    // icosphere gives the exact normals; the files must not carry them (see the top).
    sphere.normals.clear();
    sphere.normal_indices.clear();
    sphere.texcoords.clear();
    sphere.texcoord_indices.clear();
    for (const std::string& extension : need_files) {
      const fs::path path = dir / (name + extension);
      // PLY keeps the small writer above, so the PLY input stays byte for byte what earlier
      // runs measured; OBJ (v and f lines) and GLB (the minimal document of docs/io-gltf.md)
      // come from nk::write_mesh.
      if (extension == ".ply") {
        write_ply(path.string(), from_nk(sphere, name));
      } else {
        nk::write_mesh(path, sphere);
      }
      std::fprintf(stderr, "make_meshes: %s: %.0f MB\n", path.filename().c_str(), double(fs::file_size(path)) / 1e6);
    }
  }

  const fs::path scan_path = argv[2];
  bench::RawMesh scan = read_off(scan_path.string());
  while (scan.triangle_count() < 5'000'000) scan = subdivide(scan);
  scan.name = scan_path.stem().string() + "-" + size_label(scan.triangle_count());
  if (!made(scan.name)) save(scan);
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "make_meshes: %s\n", e.what());
  return 2;
}
