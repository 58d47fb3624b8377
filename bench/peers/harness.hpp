// What every side-by-side program shares: the mesh files they all read, the clock, and the one
// line of results each measurement prints.
//
// Fairness starts with the input. bench-peers makes every mesh once (make_meshes) and stores it
// as a raw file: a 32-byte header, then float32 x y z per vertex, then uint32 a b c per
// triangle, little endian. Every program, C++ or node, loads those same bytes, so nobody gets a
// friendlier vertex order or a different rounding of the sphere. Converting into a library's
// own mesh structure is timed too, but reported apart from the normal computation.
//
// A measurement is the median of several runs (default 5, at least 5 in bench-peers): the
// machine is shared with compilers, and the median ignores the runs they disturbed. The
// minimum is printed beside it as the best the code did when left alone.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace bench {

struct RawMesh {
  std::string name;                    // file stem: "ico9", "ico9-shuffled", ...
  std::vector<float> positions;        // 3 per vertex
  std::vector<std::uint32_t> indices;  // 3 per triangle
  std::size_t vertex_count() const { return positions.size() / 3; }
  std::size_t triangle_count() const { return indices.size() / 3; }
};

inline constexpr char raw_magic[8] = {'N', 'K', 'R', 'A', 'W', '1', 0, 0};

// Header: magic, vertex count, triangle count, 8 reserved bytes.
inline void write_raw(const std::string& path, const RawMesh& mesh) {
  std::ofstream out(path, std::ios::binary);
  const std::uint64_t header[3] = {mesh.vertex_count(), mesh.triangle_count(), 0};
  out.write(raw_magic, 8);
  out.write(reinterpret_cast<const char*>(header), sizeof header);
  out.write(reinterpret_cast<const char*>(mesh.positions.data()), std::streamsize(mesh.positions.size() * 4));
  out.write(reinterpret_cast<const char*>(mesh.indices.data()), std::streamsize(mesh.indices.size() * 4));
  if (!out) throw std::runtime_error("cannot write " + path);
}

inline RawMesh read_raw(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[8];
  std::uint64_t header[3];
  in.read(magic, 8);
  in.read(reinterpret_cast<char*>(header), sizeof header);
  if (!in || std::memcmp(magic, raw_magic, 8) != 0) throw std::runtime_error(path + ": not a raw mesh file");
  RawMesh mesh;
  const auto slash = path.find_last_of('/');
  mesh.name = path.substr(slash == std::string::npos ? 0 : slash + 1);
  mesh.name = mesh.name.substr(0, mesh.name.rfind('.'));
  mesh.positions.resize(3 * header[0]);
  mesh.indices.resize(3 * header[1]);
  in.read(reinterpret_cast<char*>(mesh.positions.data()), std::streamsize(mesh.positions.size() * 4));
  in.read(reinterpret_cast<char*>(mesh.indices.data()), std::streamsize(mesh.indices.size() * 4));
  if (!in) throw std::runtime_error(path + ": truncated");
  return mesh;
}

using Clock = std::chrono::steady_clock;

inline double elapsed_ms(Clock::time_point since) {
  return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

struct Timing {
  double median_ms = NAN;
  double min_ms = NAN;
  int runs = 0;
};

// Runs `prepare` (untimed: resetting outputs, rebuilding a scene the step consumes) and then
// `work` (timed), `runs` times.
inline Timing measure(int runs, const std::function<void()>& prepare, const std::function<void()>& work) {
  std::vector<double> ms;
  for (int r = 0; r < runs; ++r) {
    prepare();
    const auto start = Clock::now();
    work();
    ms.push_back(elapsed_ms(start));
  }
  std::sort(ms.begin(), ms.end());
  const std::size_t n = ms.size();
  return {n % 2 ? ms[n / 2] : 0.5 * (ms[n / 2 - 1] + ms[n / 2]), ms.front(), runs};
}

inline Timing measure(int runs, const std::function<void()>& work) {
  return measure(
      runs, [] {}, work);
}

// One result line, tab separated, read by bench/peers/report.cpp:
//   result  mesh  triangles  library  method  weighting  threads  build_ms  median_ms  min_ms  runs  note
// build_ms is the time to put the mesh into the library's own structure (NaN: none needed);
// a capped measurement has NaN times and says why in the note.
inline void print_result(const RawMesh& mesh, const std::string& library, const std::string& method,
                         const std::string& weighting, int threads, double build_ms, const Timing& timing,
                         const std::string& note = "") {
  std::printf("result\t%s\t%zu\t%s\t%s\t%s\t%d\t%.3f\t%.3f\t%.3f\t%d\t%s\n", mesh.name.c_str(), mesh.triangle_count(),
              library.c_str(), method.c_str(), weighting.c_str(), threads, build_ms, timing.median_ms, timing.min_ms,
              timing.runs, note.c_str());
  std::fflush(stdout);
}

// A measurement left out because it would take too long; the peers it applies to are serial.
inline void print_capped(const RawMesh& mesh, const std::string& library, const std::string& method,
                         const std::string& weighting, const std::string& why) {
  print_result(mesh, library, method, weighting, 1, NAN, Timing{}, "capped: " + why);
}

// Command line shared by the peer programs: [--runs N] mesh.raw...
struct Arguments {
  int runs = 5;
  std::vector<std::string> meshes;
  std::vector<std::string> rest;  // anything a program reads for itself (--max-triangles ...)
};

inline Arguments parse_arguments(int argc, char** argv) {
  Arguments arguments;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--runs" && i + 1 < argc) {
      arguments.runs = std::max(1, std::atoi(argv[++i]));
    } else if (a.size() > 4 && a.compare(a.size() - 4, 4, ".raw") == 0) {
      arguments.meshes.push_back(a);
    } else {
      arguments.rest.push_back(a);
    }
  }
  return arguments;
}

// A sum of the output, printed to stderr, so that no compiler can drop a computation whose
// result is never read, and so that a run that produced garbage shows it.
template <typename Real>
inline double checksum(const Real* values, std::size_t count) {
  double sum = 0;
  for (std::size_t i = 0; i < count; ++i) sum += std::fabs(double(values[i]));
  return sum;
}

}  // namespace bench
