// `normalkit normals IN -o OUT`: read a mesh, compute normals, write it back with them.
//
// By default the normals are vertex normals (normals.hpp). With a sharp-feature option
// (--crease, --smoothing-groups, --sharp-edges, --flat-faces, --smooth-non-manifold,
// --weighted-normal) they are corner normals (corners.hpp), and the mesh is written with its
// vertices split where their corners' normals differ (split.hpp), so that any viewer shows the
// sharp edges: faces keep their input order and corner order. Before the normals,
// --weld-tolerance welds the mesh (weld.hpp), --orient repairs its winding (orient.hpp) and
// --reorder renumbers the vertices for locality (split.hpp) and --reorder-faces the faces too
// (face_order.hpp); --orient and --reorder-faces are the only options that change faces. After
// them, --weld merges the vertices whose whole tuple (position, normal, texcoord, properties) is
// identical (merge_identical_vertices), so a triangle soup comes out indexed: the cube as 8
// vertices smooth, 24 with creases.
//
// Everything the input held survives into OUT as far as OUT's format can store it; the normals
// replace any the input had. --encoding chooses PLY's or STL's encoding (by default a PLY is
// written in the input's encoding). Output is written to a temporary file and renamed into place.
// Usage errors (bad flags, a malformed --weighted-normal, face-influence without
// --face-strength) exit 1 while parsing; input errors, a malformed list file among them
// (sharp_inputs.hpp), are nk::Error and exit 2.
#include <algorithm>
#include <array>
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>
#include <sys/resource.h>
#include <tbb/global_control.h>

#include "commands.hpp"
#include "normalkit/corners.hpp"
#include "normalkit/error.hpp"
#include "normalkit/face_order.hpp"
#include "normalkit/huge_pages.hpp"
#include "normalkit/io.hpp"
#include "normalkit/normals.hpp"
#include "normalkit/orient.hpp"
#include "normalkit/split.hpp"
#include "normalkit/weld.hpp"
#include "progress.hpp"
#include "sharp_inputs.hpp"

namespace nk::cli {
namespace {

struct NormalsArguments {
  std::string input;
  std::string output;
  std::string weighting = "angle";
  bool weld = false;
  int threads = 0;
  bool strict = false;
  bool stats = false;
  // Sharp features and repairs; the optionals are empty when the flag is not given.
  std::optional<float> crease_degrees;
  bool smoothing_groups = false;
  std::string sharp_edges_file;
  std::string flat_faces_file;
  bool smooth_non_manifold = false;
  std::string face_strength_file;
  std::optional<double> weld_tolerance;
  bool orient = false;
  bool reorder = false;
  std::string reorder_faces;    // --reorder-faces[=cpu|gpu] as given; empty: not given
  std::string weighted_normal;  // the spec as given; empty: not given
  std::string encoding;         // --encoding as given; empty: the writer's default

  bool sharp_mode() const {
    return crease_degrees || smoothing_groups || !sharp_edges_file.empty() || !flat_faces_file.empty() ||
           smooth_non_manifold || !weighted_normal.empty();
  }
};

// --- the run ---------------------------------------------------------------------------------

// --encoding: PLY's three encodings, STL's two; without it PLY is written in the input's encoding
// (Mesh::source_encoding: a PLY's, an STL's ascii or binary, else binary little endian) and STL
// binary (io.hpp, WriteOptions).
WriteOptions write_options(const NormalsArguments& arguments) {
  WriteOptions options;
  if (arguments.encoding == "ascii") {
    options.ply_encoding = PlyEncoding::Ascii;
    options.stl_ascii = true;
  } else if (arguments.encoding == "binary") {
    options.ply_encoding = PlyEncoding::BinaryLittleEndian;
  } else if (arguments.encoding == "binary-big-endian") {
    options.ply_encoding = PlyEncoding::BinaryBigEndian;
  }
  return options;
}

// A usage error (exit 1) when --encoding names what the output format cannot do. An output name
// without a known extension is left to the run, which reports it as before.
void check_encoding(const std::string& encoding, const std::string& output) {
  FileFormat format{};
  try {
    format = format_from_path(output);
  } catch (const Error&) {
    return;
  }
  if (format != FileFormat::Ply && format != FileFormat::Stl)
    throw CLI::ValidationError("--encoding", "applies to .ply and .stl output, not '" +
                                                 std::filesystem::path(output).extension().string() + "'");
  if (format == FileFormat::Stl && encoding == "binary-big-endian")
    throw CLI::ValidationError("--encoding", "STL is ascii or binary (little endian); binary-big-endian is PLY's");
}

// The list files, read before the mesh (they are small, so a bad one fails before a long read),
// and what they become once the mesh is there.
struct ListedInputs {
  std::vector<ListedEdge> edges;
  std::vector<ListedFace> flat_faces;
  std::vector<ListedFace> face_strengths;
  // Per face (empty when not given), and the sharp edges in the numbering of the mesh.
  std::vector<std::uint8_t> flat;
  std::vector<std::uint8_t> strength;
  std::vector<std::array<std::uint32_t, 2>> sharp_edges;
};

struct Summary {
  std::size_t read_vertices = 0;    // as read
  std::size_t input_vertices = 0;   // before the normals (after --weld-tolerance)
  std::size_t split_vertices = 0;   // after the split (sharp mode, or UV seams)
  std::size_t merged_vertices = 0;  // removed by --weld's merge
  std::size_t welded_by_tolerance = 0;
  std::optional<OrientReport> orientation;
  Diagnostics vertex;                       // vertex-normal mode
  std::optional<CornerDiagnostics> corner;  // sharp mode
  std::size_t listed_edges = 0;
};

// With --weld, winding follows the welded connectivity (seam duplicates are one vertex), while
// the mesh keeps its vertices.
OrientReport orient_mesh(Mesh& mesh, bool weld) {
  if (!weld) return orient(mesh);
  const Weld welded = weld_vertices(mesh.positions);
  std::vector<std::uint32_t> indices(mesh.indices.size());
  for (std::size_t c = 0; c < indices.size(); ++c) indices[c] = welded.representatives[welded.remap[mesh.indices[c]]];
  Orientation orientation = orient_faces(MeshView{mesh.positions, indices, mesh.face_offsets});
  flip_faces(mesh, orientation.flip);
  return std::move(orientation.report);
}

// --reorder: vertices renumbered in order of first use by the faces (split.hpp), so that the
// normal kernels and every later per-vertex pass walk memory in order. The listed sharp edges
// follow their vertices. On a mesh whose vertex order is scattered this costs less than it saves
// in the one normal computation (docs/benchmarks.md).
void reorder_vertices(Mesh& mesh, std::vector<std::array<std::uint32_t, 2>>& sharp_edges) {
  const std::vector<std::uint32_t> new_to_old = first_use_order(mesh.view());
  mesh = renumber_vertices(std::move(mesh), new_to_old);
  if (sharp_edges.empty()) return;  // the inverse order is only needed for them
  std::vector<std::uint32_t> old_to_new(new_to_old.size());
  for (std::size_t n = 0; n < new_to_old.size(); ++n) old_to_new[new_to_old[n]] = std::uint32_t(n);
  for (auto& edge : sharp_edges) edge = {old_to_new[edge[0]], old_to_new[edge[1]]};
}

// --reorder-faces: the faces in vertex-cache order within their runs of equal material, group,
// smoothing group and glTF primitive (face_order.hpp), the per-face list inputs moved with them,
// then the vertices renumbered as --reorder does, since their old numbering follows the old face
// order. It costs more than it saves in one normal computation; it pays for what reads the
// mesh many times (a reused Topology, a GPU drawing it), docs/gpu-output-and-orientation.md.
// `target` is the flag's value: "cpu" (the default) or "gpu".
void reorder_faces_and_vertices(Mesh& mesh, ListedInputs& listed, const std::string& target) {
  const std::vector<std::uint32_t> new_to_old =
      vertex_cache_face_order(mesh, target == "gpu" ? FaceOrderFor::Gpu : FaceOrderFor::CpuPasses);
  mesh = renumber_faces(std::move(mesh), new_to_old);
  for (std::vector<std::uint8_t>* per_face : {&listed.flat, &listed.strength}) {
    if (per_face->empty()) continue;
    std::vector<std::uint8_t> moved(per_face->size());
    for (std::size_t n = 0; n < moved.size(); ++n) moved[n] = (*per_face)[new_to_old[n]];
    *per_face = std::move(moved);
  }
  reorder_vertices(mesh, listed.sharp_edges);
}

SharpFeatures sharp_features(const NormalsArguments& arguments, const Mesh& mesh, const ListedInputs& listed) {
  SharpFeatures sharp;
  sharp.crease_angle_degrees = arguments.crease_degrees;
  if (arguments.smoothing_groups) {
    if (mesh.face_smoothing_groups.empty())
      std::fprintf(stderr, "note: %s has no smoothing groups; --smoothing-groups changes nothing\n",
                   arguments.input.c_str());
    sharp.smoothing_groups = mesh.face_smoothing_groups;
  }
  sharp.sharp_edges = listed.sharp_edges;
  sharp.flat_faces = listed.flat;
  sharp.sharp_non_manifold = !arguments.smooth_non_manifold;
  return sharp;
}

// The split (split.hpp), with what names vertices outside the faces (OBJ l/p, PLY edges) moved
// to each vertex's first copy, which split_vertices leaves to its caller. Returns the vertex count.
std::size_t split_mesh(Mesh& mesh, std::span<const Vec3> corner_normals) {
  SplitMesh split = split_vertices(std::move(mesh), corner_normals);
  if (!split.mesh.obj_extra_statements.empty() || !split.mesh.extra_elements.empty()) {
    // new_to_old is non-decreasing and names every input vertex at least once.
    std::vector<std::uint32_t> first_copy(split.new_to_old.empty() ? 0 : split.new_to_old.back() + 1);
    for (std::size_t n = split.new_to_old.size(); n-- > 0;) first_copy[split.new_to_old[n]] = std::uint32_t(n);
    renumber_vertex_references(split.mesh, first_copy);
  }
  mesh = std::move(split.mesh);
  return mesh.vertex_count();
}

// Corner normals (or Blender's weighted normals), then the split. Returns the diagnostics.
CornerDiagnostics compute_corner_normals(const NormalsArguments& arguments, const NormalOptions& options,
                                         const SharpFeatures& sharp, std::span<const std::uint8_t> face_strength,
                                         Mesh& mesh, Summary& summary, Timings& timings) {
  // Uninitialised: every corner is written (CornerNormals.EveryCornerIsWrittenWhateverItHeldBefore),
  // in parallel, so the 12 bytes per corner are faulted in by the threads that fill them rather
  // than zeroed first on one thread.
  const LargeBuffer<Vec3> buffer = make_large_buffer<Vec3>(mesh.indices.size());
  const std::span<Vec3> normals(buffer.get(), mesh.indices.size());
  const CornerDiagnostics diagnostics = timings.run("normals", "computing corner normals", [&] {
    if (!arguments.weighted_normal.empty()) {
      WeightedNormalOptions weighted = parse_weighted_normal(arguments.weighted_normal).options;
      weighted.sharp = sharp;
      weighted.face_strength = face_strength;
      weighted.weld = options.weld;
      weighted.strict = options.strict;
      return weighted_normals(mesh.view(), normals, weighted);
    }
    const CornerOptions corner{
        .weighting = options.weighting, .sharp = sharp, .weld = options.weld, .strict = options.strict};
    return corner_normals(mesh.view(), normals, corner);
  });
  summary.split_vertices = timings.run("split", "splitting vertices", [&] { return split_mesh(mesh, normals); });
  return diagnostics;
}

std::string describe_normals(const NormalsArguments& arguments, const NormalOptions& options) {
  if (!arguments.weighted_normal.empty()) {
    const WeightedNormalSpec spec = parse_weighted_normal(arguments.weighted_normal);
    const WeightedNormalOptions& w = spec.options;
    return fmt::format("weighted normals ({}, weight {}, threshold {}{}{})", to_string(w.mode), w.weight, w.threshold,
                       w.keep_sharp ? ", keep sharp" : "", spec.face_influence ? ", face influence" : "");
  }
  return fmt::format("{}-weighted {}normals", to_string(options.weighting), arguments.sharp_mode() ? "corner " : "");
}

void print_notes(const Summary& s) {
  if (s.corner && s.corner->total() > 0)
    std::fprintf(stderr, "note: %zu degenerate faces, %zu isolated fans (zero normal), %zu cancelled fans\n",
                 s.corner->degenerate_faces, s.corner->isolated_fans, s.corner->cancelled_fans);
  if (!s.corner && s.vertex.total() > 0)
    std::fprintf(stderr, "note: %zu degenerate faces, %zu isolated vertices (zero normal), %zu cancelled vertices\n",
                 s.vertex.degenerate_faces, s.vertex.isolated_vertices, s.vertex.cancelled_vertices);
  if (s.corner && s.corner->edges.unmatched_listed > 0)
    std::fprintf(stderr, "note: %zu listed sharp edges are no edge of the mesh\n", s.corner->edges.unmatched_listed);
  if (s.orientation) {
    if (!s.orientation->non_manifold_edges.empty())
      std::fprintf(stderr, "note: --orient: %zu non-manifold edges; winding was not carried across them\n",
                   s.orientation->non_manifold_edges.size());
    std::size_t non_orientable = 0;
    for (const OrientedComponent& c : s.orientation->components) non_orientable += !c.orientable;
    if (non_orientable > 0)
      std::fprintf(stderr, "note: --orient: %zu components are not orientable (%zu edges left inconsistent)\n",
                   non_orientable, s.orientation->conflict_edges.size());
  }
}

void print_stats(const Mesh& mesh, const NormalsArguments& arguments, const NormalOptions& options, const Summary& s,
                 const Timings& timings) {
  std::fprintf(stderr, "input vertices      %zu\n", s.read_vertices);
  std::fprintf(stderr, "vertices            %zu\n", mesh.vertex_count());
  std::fprintf(stderr, "faces               %zu\n", mesh.face_count());
  std::fprintf(stderr, "weighting           %s\n",
               arguments.weighted_normal.empty() ? to_string(options.weighting) : "weighted-normal");
  if (s.corner) {
    const CornerDiagnostics& d = *s.corner;
    std::fprintf(stderr, "unsplit vertices    %zu\n", s.input_vertices);
    std::fprintf(stderr, "added by split      %zu\n", s.split_vertices - s.input_vertices);
    std::fprintf(stderr, "smooth fans         %zu\n", d.fans);
    std::fprintf(stderr,
                 "sharp edges         %zu (crease %zu, smoothing groups %zu, listed %zu, flat faces %zu, non-manifold "
                 "%zu%s)\n",
                 d.edges.sharp, d.edges.by_crease_angle, d.edges.by_smoothing_group, d.edges.by_list,
                 d.edges.by_flat_face, d.edges.non_manifold, arguments.smooth_non_manifold ? " kept smooth" : "");
    if (!arguments.sharp_edges_file.empty())
      std::fprintf(stderr, "listed edges        %zu (%zu not in the mesh)\n", s.listed_edges, d.edges.unmatched_listed);
    std::fprintf(stderr, "degenerate faces    %zu\n", d.degenerate_faces);
    std::fprintf(stderr, "isolated fans       %zu\n", d.isolated_fans);
    std::fprintf(stderr, "cancelled fans      %zu\n", d.cancelled_fans);
  } else {
    std::fprintf(stderr, "degenerate faces    %zu\n", s.vertex.degenerate_faces);
    std::fprintf(stderr, "isolated vertices   %zu\n", s.vertex.isolated_vertices);
    std::fprintf(stderr, "cancelled vertices  %zu\n", s.vertex.cancelled_vertices);
  }
  const std::size_t welded = s.welded_by_tolerance + (s.corner ? s.corner->welded_vertices : s.vertex.welded_vertices);
  if (options.weld) {
    std::fprintf(stderr, "welded vertices     %zu\n", welded);
    std::fprintf(stderr, "merged vertices     %zu\n", s.merged_vertices);
  }
  if (s.orientation) {
    std::fprintf(stderr, "flipped faces       %zu\n", s.orientation->flipped_faces);
    std::fprintf(stderr, "oriented components %zu\n", s.orientation->components.size());
    std::fprintf(stderr, "non-manifold edges  %zu\n", s.orientation->non_manifold_edges.size());
    std::fprintf(stderr, "conflict edges      %zu\n", s.orientation->conflict_edges.size());
  }
  for (const auto& [name, seconds] : timings.phases) std::fprintf(stderr, "time %-14s %.3f s\n", name.c_str(), seconds);
  // The process's peak resident memory so far, i.e. of the whole run (the output is written):
  // what /usr/bin/time -v reports as its maximum resident set size. Linux gives it in KiB.
  rusage usage{};
  if (getrusage(RUSAGE_SELF, &usage) == 0)
    std::fprintf(stderr, "peak memory         %.1f MiB\n", double(usage.ru_maxrss) / 1024.0);
}

void run_normals(const NormalsArguments& arguments) {
  std::unique_ptr<tbb::global_control> thread_limit;
  if (arguments.threads > 0)
    thread_limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                         std::size_t(arguments.threads));
  NormalOptions options;
  options.weighting = parse_weighting(arguments.weighting);
  options.weld = arguments.weld;
  options.strict = arguments.strict;
  format_from_path(arguments.output);  // fail on a bad output name before the work
  ListedInputs listed;
  if (!arguments.sharp_edges_file.empty()) listed.edges = read_sharp_edges(arguments.sharp_edges_file);
  if (!arguments.flat_faces_file.empty()) listed.flat_faces = read_flat_faces(arguments.flat_faces_file);
  if (!arguments.face_strength_file.empty()) listed.face_strengths = read_face_strengths(arguments.face_strength_file);

  Timings timings;
  Mesh mesh = timings.run("read", "reading " + arguments.input, [&] { return read_mesh(arguments.input); });
  Summary summary;
  summary.read_vertices = mesh.vertex_count();
  summary.listed_edges = listed.edges.size();
  std::optional<Weld> weld;
  if (arguments.weld_tolerance) {
    weld = timings.run("weld", "welding",
                       [&] { return weld_vertices(mesh.positions, {.tolerance = *arguments.weld_tolerance}); });
    apply_weld(*weld, mesh);
    summary.welded_by_tolerance = weld->merged();
  }
  // Faces keep their numbers through every step before the normals; vertices follow the weld.
  listed.sharp_edges =
      resolve_sharp_edges(listed.edges, arguments.sharp_edges_file, summary.read_vertices, weld ? &*weld : nullptr);
  if (!arguments.flat_faces_file.empty())
    listed.flat = per_face_values(listed.flat_faces, arguments.flat_faces_file, mesh.face_count(), 0);
  if (!arguments.face_strength_file.empty())
    listed.strength = per_face_values(listed.face_strengths, arguments.face_strength_file, mesh.face_count(), 1);
  if (arguments.orient)
    summary.orientation = timings.run("orient", "orienting faces", [&] { return orient_mesh(mesh, arguments.weld); });
  if (!arguments.reorder_faces.empty())
    timings.run("reorder", "reordering faces and vertices",
                [&] { reorder_faces_and_vertices(mesh, listed, arguments.reorder_faces); });
  else if (arguments.reorder)
    timings.run("reorder", "reordering vertices", [&] { reorder_vertices(mesh, listed.sharp_edges); });
  summary.input_vertices = mesh.vertex_count();
  summary.split_vertices = mesh.vertex_count();

  if (arguments.sharp_mode()) {
    summary.corner = compute_corner_normals(arguments, options, sharp_features(arguments, mesh, listed),
                                            listed.strength, mesh, summary, timings);
  } else {
    std::vector<Vec3> normals(mesh.vertex_count());
    summary.vertex =
        timings.run("normals", "computing normals", [&] { return vertex_normals(mesh.view(), normals, options); });
    mesh.normals = std::move(normals);
    mesh.normal_indices.clear();
    if (!mesh.texcoord_indices.empty() && format_from_path(arguments.output) != FileFormat::Obj) {
      // OBJ texcoords are per corner; PLY and OFF hold one per vertex. Split the vertices whose
      // corners carry different texcoords (UV seams), so nothing is lost in the conversion.
      std::vector<Vec3> corner_normals(mesh.indices.size());
      for (std::size_t c = 0; c < corner_normals.size(); ++c) corner_normals[c] = mesh.normals[mesh.indices[c]];
      summary.split_vertices =
          timings.run("split", "splitting UV seams", [&] { return split_mesh(mesh, corner_normals); });
    }
  }
  if (arguments.weld) {
    // The normals agree wherever positions do (welded adjacency) unless a sharp feature split
    // them: merging the identical tuples gives the smallest mesh that shades the same.
    timings.run("merge", "merging identical vertices", [&] { mesh = merge_identical_vertices(std::move(mesh)); });
    summary.merged_vertices = summary.split_vertices - mesh.vertex_count();
  }
  release_scratch_memory();  // the computing is done: the pool's scratch would only add to the peak
  timings.run("write", "writing " + arguments.output,
              [&] { write_mesh(arguments.output, mesh, write_options(arguments)); });
  std::printf("%s: %zu vertices, %zu faces, %s -> %s\n", arguments.input.c_str(), mesh.vertex_count(),
              mesh.face_count(), describe_normals(arguments, options).c_str(), arguments.output.c_str());
  print_notes(summary);
  if (arguments.stats) print_stats(mesh, arguments, options, summary, timings);
}

// CLI11's PositiveNumber says "Value 0 not in range 0 to 1.797693e+308"; CLI11 puts the
// option's name before this message ("--threads: must be a positive integer, not '0'").
CLI::Validator positive_integer() {
  return CLI::Validator(
      [](const std::string& text) {
        int value = 0;
        const auto [rest, error] = std::from_chars(text.data(), text.data() + text.size(), value);
        if (error != std::errc() || rest != text.data() + text.size() || value < 1)
          return "must be a positive integer, not '" + text + "'";
        return std::string();
      },
      "POSITIVE");
}

}  // namespace

Command add_normals_command(CLI::App& app) {
  auto arguments = std::make_shared<NormalsArguments>();
  CLI::App* command = app.add_subcommand(
      "normals", "Compute normals (per vertex, or per corner with split vertices) and write a mesh with them");
  command->add_option("input", arguments->input, "Input mesh (.obj .ply .stl .off .glb .gltf)")->required();
  command
      ->add_option("-o,--output", arguments->output,
                   "Output mesh (.obj .ply .stl .off .glb .gltf); the format follows the extension")
      ->required();
  CLI::Option* weighting =
      command->add_option("--weighting", arguments->weighting, "Corner weighting (default angle)")
          ->check(CLI::IsMember({"uniform", "angle", "area", "max", "inv-edge", "inv-sqrt-edge", "area-angle"}));
  CLI::Option* weld = command->add_flag("--weld", arguments->weld, "Vertices at identical positions share one normal");
  command->add_option("--threads", arguments->threads, "Worker threads (default: all cores)")
      ->type_name("N")
      ->check(positive_integer());
  command
      ->add_option("--encoding", arguments->encoding,
                   "PLY or STL output: ascii, binary (little endian) or binary-big-endian (PLY only); default: PLY "
                   "as the input was, STL binary")
      ->type_name("ENC")
      ->check(CLI::IsMember({"ascii", "binary", "binary-big-endian"}));
  command->add_flag("--strict", arguments->strict, "Fail on degenerate faces, isolated or cancelled vertices");
  command->add_flag("--stats", arguments->stats, "Print counts, diagnostics and phase times to stderr");

  // Sharp features: any of these writes corner normals with split vertices.
  command
      ->add_option("--crease", arguments->crease_degrees,
                   "Edges whose faces' normals differ by more than DEG degrees are sharp")
      ->type_name("DEG")
      ->check(CLI::Range(0.0f, 180.0f));
  command->add_flag("--smoothing-groups", arguments->smoothing_groups,
                    "Faces share normals only within one OBJ smoothing group ('s off' faces are flat)");
  command
      ->add_option("--sharp-edges", arguments->sharp_edges_file,
                   "Text file of sharp edges: two 0-based vertex indices per line, '#' starts a comment")
      ->type_name("FILE");
  command
      ->add_option("--flat-faces", arguments->flat_faces_file,
                   "Text file of flat faces (every edge sharp): one 0-based face index per line, '#' starts a comment")
      ->type_name("FILE");
  command->add_flag("--smooth-non-manifold", arguments->smooth_non_manifold,
                    "Edges with more than two faces are not sharp by themselves (default: they are)");
  command
      ->add_option("--weighted-normal", arguments->weighted_normal,
                   "Blender's Weighted Normal: mode=face-area|corner-angle|face-area-angle,weight=N (1..100),"
                   "threshold=X,keep-sharp,face-influence (any subset, comma separated)")
      ->type_name("SPEC")
      ->check([](const std::string& spec) {
        try {
          parse_weighted_normal(spec);
          return std::string();
        } catch (const std::invalid_argument& error) {
          return std::string(error.what());
        }
      })
      ->excludes(weighting);
  command
      ->add_option("--face-strength", arguments->face_strength_file,
                   "With --weighted-normal face-influence: text file of 'FACE weak|medium|strong' lines (0-based "
                   "faces; unlisted faces are medium)")
      ->type_name("FILE");
  // Repairs, before the normals.
  command
      ->add_option("--weld-tolerance", arguments->weld_tolerance,
                   "With --weld: first merge vertices closer than REL times the bounding-box diagonal")
      ->type_name("REL")
      ->check(CLI::NonNegativeNumber)
      ->needs(weld);
  command->add_flag("--orient", arguments->orient,
                    "Make face winding consistent and outward first (closed parts by volume; see docs)");
  command->add_flag("--reorder", arguments->reorder,
                    "Renumber vertices in order of first use by the faces (faster on scattered vertex orders; "
                    "faces keep their order)");
  // A flag with an optional value: --reorder-faces is --reorder-faces=cpu.
  command
      ->add_flag("--reorder-faces{cpu}", arguments->reorder_faces,
                 "Reorder faces for vertex locality (vertex-cache order, within runs of equal material, group and "
                 "smoothing group), then renumber vertices as --reorder does; pays when the mesh is read many times. "
                 "=cpu (the default): for normalkit's and other CPU passes; =gpu: for a GPU's vertex cache")
      ->check(CLI::IsMember({"cpu", "gpu"}));
  // face-influence and --face-strength only make sense together: each without the other is a
  // usage error, found once every option is parsed.
  command->final_callback([arguments] {
    if (!arguments->encoding.empty()) check_encoding(arguments->encoding, arguments->output);
    const bool influence =
        !arguments->weighted_normal.empty() && parse_weighted_normal(arguments->weighted_normal).face_influence;
    if (influence && arguments->face_strength_file.empty())
      throw CLI::ValidationError("--weighted-normal",
                                 "face-influence needs --face-strength FILE (the faces' strengths)");
    if (!influence && !arguments->face_strength_file.empty())
      throw CLI::ValidationError("--face-strength", "needs --weighted-normal with face-influence");
  });
  return [arguments] { run_normals(*arguments); };
}

}  // namespace nk::cli
