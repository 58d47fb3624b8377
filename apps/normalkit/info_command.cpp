// `normalkit info IN`: what a mesh file holds and what shape its topology is in. Reading and the
// analysis report progress on stderr when they run longer than a second (progress.hpp), as the
// phases of `normalkit normals` do.
#include <algorithm>
#include <cstdio>
#include <limits>

#include "commands.hpp"
#include "normalkit/analysis.hpp"
#include "normalkit/io.hpp"
#include "progress.hpp"

namespace nk::cli {
namespace {

void print_attributes(const Mesh& mesh) {
  std::string list;
  auto add = [&](const std::string& name) { list += (list.empty() ? "" : ", ") + name; };
  if (!mesh.normals.empty()) add(mesh.normal_indices.empty() ? "normals (per vertex)" : "normals (per corner)");
  if (!mesh.texcoords.empty()) add(mesh.texcoord_indices.empty() ? "texcoords (per vertex)" : "texcoords (per corner)");
  for (const Property& p : mesh.vertex_properties) add("vertex " + p.name);
  for (const Property& p : mesh.face_properties) add("face " + p.name);
  for (const ExtraElement& e : mesh.extra_elements) add("element " + e.name);
  if (!mesh.face_smoothing_groups.empty()) add("smoothing groups");
  if (!mesh.face_materials.empty()) add(std::to_string(mesh.material_names.size()) + " materials");
  if (!mesh.face_groups.empty()) add(std::to_string(mesh.group_names.size()) + " groups");
  std::printf("attributes          %s\n", list.empty() ? "none" : list.c_str());
}

void run_info(const std::string& input) {
  Timings timings;
  const Mesh mesh = timings.run("read", "reading " + input, [&] { return read_mesh(input); });
  const MeshReport report = timings.run("analyze", "analysing " + input, [&] { return analyze(mesh.view()); });
  std::printf("file                %s\n", input.c_str());
  std::printf("vertices            %zu\n", mesh.vertex_count());
  std::printf("faces               %zu (%zu triangles, %zu polygons)\n", mesh.face_count(), report.triangles,
              mesh.face_count() - report.triangles);
  std::printf("corners             %zu\n", mesh.indices.size());
  if (mesh.vertex_count() > 0)
    std::printf("bounds              (%g, %g, %g) .. (%g, %g, %g)\n", report.bounds_min.x, report.bounds_min.y,
                report.bounds_min.z, report.bounds_max.x, report.bounds_max.y, report.bounds_max.z);
  print_attributes(mesh);
  std::printf("degenerate faces    %zu\n", report.degenerate_faces);
  std::printf("unused vertices     %zu\n", report.unused_vertices);
  std::printf("edges               %zu\n", report.edges);
  std::printf("boundary edges      %zu\n", report.boundary_edges);
  std::printf("non-manifold edges  %zu\n", report.non_manifold_edges);
  std::printf("inconsistently oriented edges %zu\n", report.inconsistent_edges);
  std::printf("connected components %zu\n", report.components);
}

}  // namespace

Command add_info_command(CLI::App& app) {
  auto input = std::make_shared<std::string>();
  CLI::App* command = app.add_subcommand("info", "Print counts, bounds, attributes and topology checks of a mesh");
  command->add_option("input", *input, "Input mesh (.obj .ply .stl .off .glb .gltf)")->required();
  return [input] { run_info(*input); };
}

}  // namespace nk::cli
