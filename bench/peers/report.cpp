// report: turns the lines the side-by-side programs printed into the tables of
// docs/benchmarks.md (Markdown on stdout).
//
//   nk_peer_report results.tsv > tables.md
//
// Input lines, tab separated:
//   result  mesh triangles library method weighting threads build_ms median_ms min_ms runs note
//   machine key value                       what the numbers were measured on
//   file    tool wall_s peak_rss_kib note format   one file-to-file run (several per tool and
//                                           format: median wall); no format (older runs): PLY
//   phase   tool read_ms normals_ms write_ms [vertices triangles]   of the file line before
//   fileinput format file bytes             the input of a file-to-file format
//   skip    what why                        a program that did not run
// Every ratio is a time divided by another time of the same mesh from the same run: the
// reference is normalkit's area-weighted vertex_normals on 1 thread (what most peers compute,
// on the thread count most of them use), and the floor is the streaming copy on 1 thread.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

namespace {

struct Row {
  std::string mesh, library, method, weighting, note;
  std::size_t triangles = 0;
  int threads = 0, runs = 0;
  double build_ms = NAN, median_ms = NAN, min_ms = NAN;
};

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream in(line);
  std::string field;
  while (std::getline(in, field, '\t')) fields.push_back(field);
  return fields;
}

double number(const std::string& text) {
  try {
    return std::stod(text);
  } catch (...) {
    return NAN;
  }
}

std::string format(const char* pattern, double value) {
  char text[64];
  std::snprintf(text, sizeof text, pattern, value);
  return text;
}

// Three significant digits or so: enough for numbers that vary by a few percent run to run.
std::string ms(double value) {
  if (!std::isfinite(value)) return "–";
  return format(value < 10 ? "%.2f" : value < 100 ? "%.1f" : "%.0f", value);
}

std::string ratio(double value) {
  if (!std::isfinite(value)) return "–";
  return format(value < 10 ? "%.2f×" : value < 100 ? "%.1f×" : "%.0f×", value);
}

std::string mtri_per_s(const Row& r) {
  if (!std::isfinite(r.median_ms)) return "–";
  const double rate = double(r.triangles) / (r.median_ms * 1e3);
  return format(rate < 1 ? "%.2f" : rate < 10 ? "%.1f" : "%.0f", rate);
}

std::string threads(const Row& r) { return r.threads > 0 ? std::to_string(r.threads) : "–"; }

bool is_reference(const Row& r) {
  return r.library == "normalkit" && r.method == "vertex_normals" && r.weighting == "area" && r.threads == 1;
}
bool is_floor(const Row& r) { return r.library == "floor" && r.threads == 1; }

// The rows of the overview and of the per-mesh tables: the floor, every peer, and normalkit's
// area and angle paths, corner normals, face normals and Topology build. normalkit's other
// weightings get a table of their own.
bool in_overview(const Row& r) {
  if (r.library != "normalkit") return true;
  if (r.method == "vertex_normals" || r.method == "vertex_normals, reused Topology") {
    return r.weighting == "area" || r.weighting == "angle";
  }
  return true;
}

// What identifies a row across meshes.
std::string row_key(const Row& r) {
  return r.library + "\t" + r.method + "\t" + r.weighting + "\t" + std::to_string(r.threads);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s results.tsv\n", argv[0]);
    return 1;
  }
  std::ifstream in(argv[1]);
  std::vector<Row> rows;
  std::vector<std::pair<std::string, std::string>> machine, skips;
  // File to file, per format (in the order the run met them) and per tool within it.
  struct FileTool {
    std::string format, tool;
    std::vector<std::vector<std::string>> runs;
    std::vector<std::string> phase;
  };
  std::vector<FileTool> file_tools;
  std::vector<std::string> file_formats;
  std::map<std::string, std::pair<std::string, double>> file_inputs;  // format -> file, bytes
  FileTool* last_file = nullptr;
  std::string line;
  while (std::getline(in, line)) {
    const auto f = split(line);
    if (f.empty()) continue;
    if (f[0] == "result" && f.size() >= 11) {
      Row r;
      r.mesh = f[1];
      r.triangles = std::size_t(number(f[2]));
      r.library = f[3];
      r.method = f[4];
      r.weighting = f[5];
      r.threads = int(number(f[6]));
      r.build_ms = number(f[7]);
      r.median_ms = number(f[8]);
      r.min_ms = number(f[9]);
      r.runs = int(number(f[10]));
      r.note = f.size() > 11 ? f[11] : "";
      rows.push_back(r);
    } else if (f[0] == "machine" && f.size() >= 3) {
      machine.emplace_back(f[1], f[2]);
    } else if (f[0] == "skip" && f.size() >= 3) {
      skips.emplace_back(f[1], f[2]);
    } else if (f[0] == "file" && f.size() >= 4) {
      const std::string file_format = f.size() > 5 && !f[5].empty() ? f[5] : "PLY";
      auto it = std::find_if(file_tools.begin(), file_tools.end(),
                             [&](const FileTool& t) { return t.format == file_format && t.tool == f[1]; });
      if (it == file_tools.end()) it = file_tools.insert(file_tools.end(), FileTool{file_format, f[1], {}, {}});
      if (std::find(file_formats.begin(), file_formats.end(), file_format) == file_formats.end()) {
        file_formats.push_back(file_format);
      }
      it->runs.push_back(f);
      last_file = &*it;  // valid until the next insert, which only a later file line makes
    } else if (f[0] == "phase" && f.size() >= 5 && last_file) {
      last_file->phase = f;  // the phases of the file-to-file run just before (the last run's)
    } else if (f[0] == "fileinput" && f.size() >= 4) {
      // Listed even when nothing ran on it, so a format every program failed on still has a row.
      file_inputs[f[1]] = {f[2], number(f[3])};
      if (std::find(file_formats.begin(), file_formats.end(), f[1]) == file_formats.end()) file_formats.push_back(f[1]);
    }
  }

  // Meshes in the order the run met them; per mesh, the two references.
  std::vector<std::string> meshes;
  std::map<std::string, std::size_t> triangles;
  std::map<std::string, double> reference, floor_ms;
  for (const Row& r : rows) {
    if (std::find(meshes.begin(), meshes.end(), r.mesh) == meshes.end()) meshes.push_back(r.mesh);
    triangles[r.mesh] = r.triangles;
    if (is_reference(r)) reference[r.mesh] = r.median_ms;
    if (is_floor(r)) floor_ms[r.mesh] = r.median_ms;
  }
  auto versus = [](const std::map<std::string, double>& base, const Row& r) {
    const auto it = base.find(r.mesh);
    return it == base.end() ? NAN : r.median_ms / it->second;
  };

  std::printf("## Machine\n\n");
  double load = 0, cpus = 0;
  for (const auto& [key, value] : machine) {
    std::printf("- %s: %s\n", key.c_str(), value.c_str());
    if (key == "load average at start") load = number(value.substr(0, value.find(' ')));
    if (key == "logical CPUs") cpus = number(value.substr(0, value.find(' ')));
  }
  // A run on a busy machine is still a fair comparison (every ratio is within one run), but its
  // absolute times are not the machine's, and 2-thread rows gain little: say so where it shows.
  if (cpus > 0 && load > cpus) {
    std::printf(
        "\n**This run was made on a busy machine** (load average %.1f on %.0f logical CPUs at the start): "
        "absolute times are several times what the machine gives when quiet, and 2-thread rows show little "
        "or no gain over 1 thread. Compare rows by their ratios, not by their milliseconds.\n",
        load, cpus);
  }

  // The performance issue's targets, each as a ratio within this run (2 threads for normalkit,
  // as the issue asks; peers as shipped), on the 5.2 M sphere unless said otherwise.
  auto find_row = [&](const std::string& mesh, const std::string& library, const std::string& method,
                      const std::string& weighting, int thread_count) -> const Row* {
    for (const Row& r : rows)
      if (r.mesh == mesh && r.library == library && r.method == method && r.weighting == weighting &&
          r.threads == thread_count && std::isfinite(r.median_ms))
        return &r;
    return nullptr;
  };
  auto starts = [](const std::string& text, const std::string& prefix) { return text.rfind(prefix, 0) == 0; };
  {
    const std::string main_mesh = "sphere-5.2M";
    const Row* area = find_row(main_mesh, "normalkit", "vertex_normals", "area", 2);
    std::printf(
        "\n## Targets\n\nFrom this run's medians; normalkit on 2 threads, peers as shipped. A ratio above 1 "
        "means normalkit is faster (or, for the floor and the weightings, how many times the reference "
        "normalkit needs).\n\n| target | measured | status |\n| --- | --- | --- |\n");
    auto target_line = [&](const std::string& what, double value, double goal, bool at_least, const std::string& how) {
      const std::string status = !std::isfinite(value)                        ? "not measured"
                                 : (at_least ? value >= goal : value <= goal) ? "met"
                                                                              : "**not met**";
      std::printf("| %s | %s %s | %s |\n", what.c_str(), ratio(value).c_str(), how.c_str(), status.c_str());
    };
    if (area) {
      const Row* fastest = nullptr;
      for (const Row& r : rows)
        if (r.mesh == main_mesh && r.library != "normalkit" && r.library != "floor" && std::isfinite(r.median_ms) &&
            r.weighting.find("crease") == std::string::npos && (!fastest || r.median_ms < fastest->median_ms))
          fastest = &r;
      if (fastest)
        target_line("area-weighted vertex normals ≥ 8× faster than the fastest peer",
                    fastest->median_ms / area->median_ms, 8, true,
                    "(" + fastest->library + " " + fastest->method + " " + ms(fastest->median_ms) + " ms ÷ " +
                        ms(area->median_ms) + " ms)");
      if (const Row* floor2 = find_row(main_mesh, "floor", "streaming read + write", "-", 2))
        target_line("area-weighted vertex normals within 4× of the memory-traffic floor",
                    area->median_ms / floor2->median_ms, 4, false,
                    "(" + ms(area->median_ms) + " ms ÷ floor " + ms(floor2->median_ms) + " ms)");
      double worst = 0;
      std::string worst_name;
      for (const Row& r : rows)
        if (r.mesh == main_mesh && r.library == "normalkit" && r.method == "vertex_normals" && r.threads == 2 &&
            r.weighting != "area" && std::isfinite(r.median_ms) && r.median_ms / area->median_ms > worst)
          worst = r.median_ms / area->median_ms, worst_name = r.weighting;
      if (!worst_name.empty())
        target_line("every other weighting within 2× of area weighting", worst, 2, false,
                    "(slowest: " + worst_name + ")");
      if (const Row* reused = find_row(main_mesh, "normalkit", "vertex_normals, reused Topology", "area", 2))
        target_line("reused Topology ≥ 1.5× faster than from scratch", area->median_ms / reused->median_ms, 1.5, true,
                    "(" + ms(area->median_ms) + " ÷ " + ms(reused->median_ms) + " ms)");
      const Row* shuffled_area = find_row(main_mesh + "-shuffled", "normalkit", "vertex_normals", "area", 2);
      if (const Row* reused =
              find_row(main_mesh + "-shuffled", "normalkit", "vertex_normals, reused Topology", "area", 2);
          reused && shuffled_area)
        target_line("reused Topology ≥ 1.5× faster than from scratch, shuffled mesh",
                    shuffled_area->median_ms / reused->median_ms, 1.5, true,
                    "(" + ms(shuffled_area->median_ms) + " ÷ " + ms(reused->median_ms) + " ms)");
      if (const Row* corner = find_row(main_mesh, "normalkit", "corner_normals, crease 30°", "area", 2))
        target_line("corner normals at 30° within 3× of vertex normals (sharp-features issue)",
                    corner->median_ms / area->median_ms, 3, false,
                    "(" + ms(corner->median_ms) + " ÷ " + ms(area->median_ms) + " ms)");
      // The per-frame case: both over a Topology built once.
      const Row* reused_area = find_row(main_mesh, "normalkit", "vertex_normals, reused Topology", "area", 2);
      if (const Row* corner =
              find_row(main_mesh, "normalkit", "corner_normals, crease 30°, reused Topology", "area", 2);
          corner && reused_area)
        target_line("corner normals at 30° within 3× of vertex normals, both over a reused Topology",
                    corner->median_ms / reused_area->median_ms, 3, false,
                    "(" + ms(corner->median_ms) + " ÷ " + ms(reused_area->median_ms) + " ms)");
      if (const Row* shuffled = shuffled_area)
        std::printf(
            "| cache-hostile order: state the slowdown | %s (shuffled ÷ ordered, %s ÷ %s ms); `vertex_normals` "
            "renumbers a copy itself, `--reorder` offered; for a scattered face order `--reorder-faces` "
            "(docs/gpu-output-and-orientation.md, Face order) | stated |\n",
            ratio(shuffled->median_ms / area->median_ms).c_str(), ms(shuffled->median_ms).c_str(),
            ms(area->median_ms).c_str());
    }
    // Corner normals against the crease-aware peers, on every mesh both ran on.
    for (const auto& m : meshes) {
      const Row* corner = find_row(m, "normalkit", "corner_normals, crease 30°", "area", 2);
      if (!corner) continue;
      for (const Row& r : rows) {
        if (r.mesh != m || !std::isfinite(r.median_ms) || r.weighting.find("crease 30") == std::string::npos) continue;
        if (starts(r.library, "libigl-style")) {  // measured beside: the issue sets no target for it
          std::printf("| corner normals at 30° beside %s %s (%s) | %s (%s ÷ %s ms) | stated |\n", r.library.c_str(),
                      r.method.c_str(), m.c_str(), ratio(r.median_ms / corner->median_ms).c_str(),
                      ms(r.median_ms).c_str(), ms(corner->median_ms).c_str());
          continue;
        }
        if (!starts(r.library, "three.js") && !starts(r.library, "assimp")) continue;
        // Appended rather than "(" + ms(...): GCC 12 warns falsely (-Wrestrict) on the latter here.
        std::string how = "(";
        how += ms(r.median_ms) + " ÷ " + ms(corner->median_ms) + " ms)";
        target_line("corner normals at 30° ≥ 20× faster than " + r.library + " " + r.method + " (" + m + ")",
                    r.median_ms / corner->median_ms, 20, true, how);
      }
    }
  }

  // Overview: one line per method, one column per mesh, "ms (÷ nk area 1T)". Then the same for
  // normalkit's every weighting.
  auto matrix = [&](bool overview) {
    std::printf("| library | method | weighting | threads |");
    for (const auto& m : meshes) std::printf(" %s |", m.c_str());
    std::printf("\n| --- | --- | --- | ---: |");
    for (std::size_t i = 0; i < meshes.size(); ++i) std::printf(" ---: |");
    std::printf("\n");
    // One line per library, method, weighting and thread count, grouped in the order the run
    // met them, so that the 1- and 2-thread lines of a method stand together.
    std::vector<const Row*> lines;
    for (const Row& r : rows) {
      if (in_overview(r) != overview || (!overview && r.library != "normalkit")) continue;
      if (std::none_of(lines.begin(), lines.end(), [&](const Row* x) { return row_key(*x) == row_key(r); }))
        lines.push_back(&r);
    }
    auto rank = [&](auto field, const Row& r) {
      return std::find_if(rows.begin(), rows.end(), [&](const Row& x) { return field(x) == field(r); }) - rows.begin();
    };
    auto library = [](const Row& x) { return x.library; };
    auto method = [](const Row& x) { return x.library + x.method; };
    auto weighting = [](const Row& x) { return x.library + x.method + x.weighting; };
    std::stable_sort(lines.begin(), lines.end(), [&](const Row* a, const Row* b) {
      return std::tuple(rank(library, *a), rank(method, *a), rank(weighting, *a), a->threads) <
             std::tuple(rank(library, *b), rank(method, *b), rank(weighting, *b), b->threads);
    });
    for (const Row* entry : lines) {
      const Row& r = *entry;
      std::printf("| %s | %s | %s | %s |", r.library.c_str(), r.method.c_str(), r.weighting.c_str(),
                  threads(r).c_str());
      for (const auto& m : meshes) {
        const auto it = std::find_if(rows.begin(), rows.end(),
                                     [&](const Row& x) { return x.mesh == m && row_key(x) == row_key(r); });
        if (it == rows.end()) {
          std::printf(" |");
        } else if (!std::isfinite(it->median_ms)) {
          std::printf(" capped |");
        } else {
          std::printf(" %s (%s) |", ms(it->median_ms).c_str(), ratio(versus(reference, *it)).c_str());
        }
      }
      std::printf("\n");
    }
  };
  std::printf(
      "\n## Overview\n\nMedian milliseconds per call and, in brackets, the time divided by normalkit's "
      "area-weighted `vertex_normals` on 1 thread for the same mesh (below 1: faster than that). "
      "Details, build times and the floor ratio per mesh further down.\n\n");
  matrix(true);
  std::printf("\n## normalkit: the other weightings\n\nSame units as the overview.\n\n");
  matrix(false);

  // Per mesh, everything measured on it.
  for (const auto& m : meshes) {
    std::printf("\n## %s (%zu triangles)\n\n", m.c_str(), triangles[m]);
    std::printf(
        "| library | method | weighting | threads | build ms | median ms | min ms | M triangles/s | "
        "÷ nk area 1T | ÷ floor 1T | runs | note |\n");
    std::printf("| --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |\n");
    for (const Row& r : rows) {
      if (r.mesh != m || !in_overview(r)) continue;
      std::printf("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %d | %s |\n", r.library.c_str(),
                  r.method.c_str(), r.weighting.c_str(), threads(r).c_str(), ms(r.build_ms).c_str(),
                  ms(r.median_ms).c_str(), ms(r.min_ms).c_str(), mtri_per_s(r).c_str(),
                  ratio(versus(reference, r)).c_str(), ratio(versus(floor_ms, r)).c_str(), r.runs, r.note.c_str());
    }
  }

  // File to file. The ratios divide Open3D's wall time and peak memory by those of the same
  // format's `normalkit normals --weighting area` (the weighting Open3D computes), so each is a
  // ratio within one run, like the tables above.
  if (!file_formats.empty()) {
    struct FileSummary {
      double wall = NAN, rss_mib = NAN;
      std::size_t runs = 0;
    };
    auto summarise = [](const FileTool& t) {
      std::vector<double> walls;
      double rss = 0;
      for (const auto& f : t.runs) {
        walls.push_back(number(f[2]));
        rss = std::max(rss, number(f[3]));
      }
      std::sort(walls.begin(), walls.end());
      const std::size_t n = walls.size();
      FileSummary s;
      s.wall = n % 2 ? walls[n / 2] : 0.5 * (walls[n / 2 - 1] + walls[n / 2]);
      s.rss_mib = rss / 1024;
      s.runs = n;
      return s;
    };
    auto find_tool = [&](const std::string& name, const std::string& prefix) -> const FileTool* {
      for (const FileTool& t : file_tools) {
        if (t.format == name && t.tool.rfind(prefix, 0) == 0) return &t;
      }
      return nullptr;
    };
    auto kind = [](const std::string& name) -> std::string {
      if (name == "PLY") return "binary PLY";
      if (name == "OBJ") return "OBJ (v and f lines)";
      if (name == "GLB") return "GLB (one primitive, POSITION and indices)";
      return name;
    };
    constexpr double target = 3;  // the performance issue's goal, in wall time

    std::printf(
        "\n## File to file: read, vertex normals, write the same format\n\n"
        "Whole processes, each run on its own: read the mesh, compute area-weighted vertex normals, write "
        "the mesh with its normals in the format it came in. The input has no normals. Median wall time "
        "of the runs and the largest peak resident memory, from `/usr/bin/time -v`. **Target (performance "
        "issue): the `normalkit` CLI at least %.0f× faster than Open3D in wall time, in every format.** "
        "*Open3D ÷ normalkit* divides Open3D's number by that of `normalkit normals --weighting area` "
        "on the same file in the same run (above 1: normalkit is faster, or smaller).\n\n",
        target);
    std::printf(
        "| format | input | Open3D wall s | normalkit wall s | Open3D ÷ normalkit, wall | %.0f× target | "
        "Open3D peak MiB | normalkit peak MiB | Open3D ÷ normalkit, memory |\n"
        "| --- | --- | ---: | ---: | ---: | --- | ---: | ---: | ---: |\n",
        target);
    for (const auto& file_format : file_formats) {
      const FileTool* open3d = find_tool(file_format, "Open3D");
      const FileTool* nk = find_tool(file_format, "normalkit normals --weighting area");
      std::string input = "–";
      if (file_inputs.count(file_format)) {
        const auto& [file, bytes] = file_inputs[file_format];
        input = "`" + file + "` (" + format("%.0f MB", bytes / 1e6) + ")";
      }
      const FileSummary o = open3d ? summarise(*open3d) : FileSummary{};
      const FileSummary n = nk ? summarise(*nk) : FileSummary{};
      const double wall_ratio = o.wall / n.wall;
      const std::string met = !std::isfinite(wall_ratio) ? "–" : wall_ratio >= target ? "met" : "**not met**";
      std::printf("| %s | %s | %s | %s | %s | %s | %s | %s | %s |\n", kind(file_format).c_str(), input.c_str(),
                  open3d ? format("%.2f", o.wall).c_str() : "not run", nk ? format("%.2f", n.wall).c_str() : "not run",
                  ratio(wall_ratio).c_str(), met.c_str(), open3d ? format("%.0f", o.rss_mib).c_str() : "–",
                  nk ? format("%.0f", n.rss_mib).c_str() : "–", ratio(o.rss_mib / n.rss_mib).c_str());
    }

    std::printf(
        "\nEvery program, with where its time went (the last run's phases: Open3D's as measured inside "
        "the program, normalkit's from `--stats`; the rest of the wall time is start-up, exit and "
        "freeing memory).\n\n"
        "| format | tool | runs | wall s (median) | peak RSS MiB | Open3D ÷ this, wall | phases (read / normals / "
        "write, ms) | note |\n| --- | --- | ---: | ---: | ---: | ---: | --- | --- |\n");
    for (const auto& file_format : file_formats) {
      const FileTool* open3d = find_tool(file_format, "Open3D");
      const double open3d_wall = open3d ? summarise(*open3d).wall : NAN;
      for (const FileTool& t : file_tools) {
        if (t.format != file_format) continue;
        const FileSummary s = summarise(t);
        std::string note = t.runs.back().size() > 4 ? t.runs.back()[4] : "";
        std::string phase;
        if (!t.phase.empty()) {
          phase = t.phase[2] + " / " + t.phase[3] + " / " + t.phase[4];
          // What the reader made of the file: a reader that does not weld would have computed
          // the normals of a different (flat-shaded) mesh.
          if (t.phase.size() >= 7) {
            note += "; read " + t.phase[5] + " vertices, " + t.phase[6] + " triangles";
          }
        }
        std::printf("| %s | %s | %zu | %s | %.0f | %s | %s | %s |\n", file_format.c_str(), t.tool.c_str(), s.runs,
                    format("%.2f", s.wall).c_str(), s.rss_mib, &t == open3d ? "–" : ratio(open3d_wall / s.wall).c_str(),
                    phase.c_str(), note.c_str());
      }
    }
  }

  if (!skips.empty()) {
    std::printf("\n## Not run\n\n");
    for (const auto& [what, why] : skips) std::printf("- %s: %s\n", what.c_str(), why.c_str());
  }
  return 0;
}
