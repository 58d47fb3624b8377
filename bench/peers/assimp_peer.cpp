// assimp 5.2: the aiProcess_GenSmoothNormals post-processing step.
//
//   nk_peer_assimp [--runs N] [--soup-max-triangles N] [--indexed-max-triangles N] mesh.raw...
//
// What it computes (PEERS.md, and assimp's GenVertexNormalsProcess.cpp): for each vertex, the
// plain average of the unit normals of the faces whose vertices lie at the same position
// (found with a SpatialSort), optionally only those within AI_CONFIG_PP_GSN_MAX_SMOOTHING_ANGLE
// of the vertex's own face. So it smooths only where a mesh repeats positions: on an indexed
// mesh each vertex belongs to one aiMesh vertex and keeps the normal of the last face that
// touches it (no smoothing at all); on a de-indexed soup, as importers of OBJ or STL produce,
// it gives uniform weighting. Both are measured. Its cost grows faster than the size (about
// with its square on soups: the SpatialSort queries), so soups larger than
// --soup-max-triangles (default 1.5 M) and indexed meshes larger than --indexed-max-triangles
// (default 6 M; 5.2 M already takes seconds per call) are not run and are marked as capped.
//
// A post-processing step can only run on a scene an Importer owns, so the mesh is built as an
// aiScene in memory, exported once to assimp's own binary format (assbin) and re-imported
// before each run, untimed; the timed part is ApplyPostProcessing alone. Building the aiScene
// is reported as build time.
#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>

#include <cstdio>
#include <memory>

#include "harness.hpp"

namespace {

// One aiMesh in one root node. `soup`: three vertices of its own per triangle.
std::unique_ptr<aiScene> make_scene(const bench::RawMesh& raw, bool soup) {
  auto scene = std::make_unique<aiScene>();
  scene->mRootNode = new aiNode("root");
  scene->mRootNode->mNumMeshes = 1;
  scene->mRootNode->mMeshes = new unsigned[1]{0};
  scene->mNumMaterials = 1;
  scene->mMaterials = new aiMaterial* [1] { new aiMaterial() };
  scene->mNumMeshes = 1;
  scene->mMeshes = new aiMesh* [1] { new aiMesh() };
  aiMesh& mesh = *scene->mMeshes[0];
  mesh.mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  const std::size_t nt = raw.triangle_count();
  mesh.mNumVertices = unsigned(soup ? 3 * nt : raw.vertex_count());
  mesh.mVertices = new aiVector3D[mesh.mNumVertices];
  auto position = [&](std::uint32_t v) {
    return aiVector3D(raw.positions[3 * v], raw.positions[3 * v + 1], raw.positions[3 * v + 2]);
  };
  if (soup) {
    for (std::size_t c = 0; c < 3 * nt; ++c) mesh.mVertices[c] = position(raw.indices[c]);
  } else {
    for (std::uint32_t v = 0; v < mesh.mNumVertices; ++v) mesh.mVertices[v] = position(v);
  }
  mesh.mNumFaces = unsigned(nt);
  mesh.mFaces = new aiFace[nt];
  for (std::size_t f = 0; f < nt; ++f) {
    aiFace& face = mesh.mFaces[f];
    face.mNumIndices = 3;
    face.mIndices = new unsigned[3];
    for (int k = 0; k < 3; ++k) face.mIndices[k] = soup ? unsigned(3 * f + k) : raw.indices[3 * f + k];
  }
  return scene;
}

void run(const bench::RawMesh& raw, const bench::Arguments& arguments, bool soup, float max_angle_degrees) {
  const auto build_start = bench::Clock::now();
  const std::unique_ptr<aiScene> scene = make_scene(raw, soup);
  const double build_ms = bench::elapsed_ms(build_start);

  Assimp::Exporter exporter;
  const aiExportDataBlob* blob = exporter.ExportToBlob(scene.get(), "assbin");
  if (!blob) throw std::runtime_error(std::string("assbin export failed: ") + exporter.GetErrorString());

  Assimp::Importer importer;
  if (max_angle_degrees > 0) importer.SetPropertyFloat(AI_CONFIG_PP_GSN_MAX_SMOOTHING_ANGLE, max_angle_degrees);
  const bench::Timing timing = bench::measure(
      arguments.runs,
      [&] {
        if (!importer.ReadFileFromMemory(blob->data, blob->size, 0, "assbin")) {
          throw std::runtime_error(std::string("assbin import failed: ") + importer.GetErrorString());
        }
      },
      [&] { importer.ApplyPostProcessing(aiProcess_GenSmoothNormals); });

  const aiMesh& mesh = *importer.GetScene()->mMeshes[0];
  if (!mesh.mNormals) throw std::runtime_error("GenSmoothNormals produced no normals");
  std::fprintf(stderr, "assimp: %s checksum %.6g\n", raw.name.c_str(),
               bench::checksum(&mesh.mNormals[0].x, 3 * std::size_t(mesh.mNumVertices)));

  std::string method = soup ? "GenSmoothNormals, de-indexed soup" : "GenSmoothNormals, indexed mesh";
  std::string weighting = soup ? "uniform (at equal positions)" : "none (last face's normal)";
  if (max_angle_degrees > 0) {
    method += ", max angle 30°";
    weighting = "uniform, crease 30°";
  }
  bench::print_result(raw, "assimp 5.2", method, weighting, 1, build_ms, timing,
                      soup ? "build time is the soup's aiScene" : "");
}

}  // namespace

int main(int argc, char** argv) try {
  const bench::Arguments arguments = bench::parse_arguments(argc, argv);
  std::size_t soup_max_triangles = 1'500'000, indexed_max_triangles = 6'000'000;
  for (std::size_t i = 0; i + 1 < arguments.rest.size(); ++i) {
    if (arguments.rest[i] == "--soup-max-triangles") soup_max_triangles = std::stoull(arguments.rest[i + 1]);
    if (arguments.rest[i] == "--indexed-max-triangles") indexed_max_triangles = std::stoull(arguments.rest[i + 1]);
  }
  for (const std::string& path : arguments.meshes) {
    const bench::RawMesh raw = bench::read_raw(path);
    if (raw.triangle_count() <= indexed_max_triangles) {
      run(raw, arguments, false, 0);
    } else {
      bench::print_capped(raw, "assimp 5.2", "GenSmoothNormals, indexed mesh", "none (last face's normal)",
                          "cost grows faster than the size (seconds per call at 5.2 M triangles); run up to " +
                              std::to_string(indexed_max_triangles / 1000000) + " M triangles");
    }
    for (float angle : {0.0f, 30.0f}) {
      if (raw.triangle_count() <= soup_max_triangles) {
        run(raw, arguments, true, angle);
      } else {
        const std::string method =
            std::string("GenSmoothNormals, de-indexed soup") + (angle > 0 ? ", max angle 30°" : "");
        bench::print_capped(raw, "assimp 5.2", method,
                            angle > 0 ? "uniform, crease 30°" : "uniform (at equal positions)",
                            "cost grows ~quadratically on soups (> 60 s at 5.2 M triangles); run up to " +
                                std::to_string(soup_max_triangles / 1000) + " k triangles");
      }
    }
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "assimp: %s\n", e.what());
  return 2;
}
