// read_mesh / write_mesh: pick the format from the extension and run its reader or writer.
#include <algorithm>
#include <cctype>

#include "io_common.hpp"

namespace nk {

FileFormat format_from_path(const std::filesystem::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (extension == ".obj") return FileFormat::Obj;
  if (extension == ".ply") return FileFormat::Ply;
  if (extension == ".stl") return FileFormat::Stl;
  if (extension == ".off") return FileFormat::Off;
  if (extension == ".glb") return FileFormat::Glb;
  if (extension == ".gltf") return FileFormat::Gltf;
  throw Error(fmt::format("{}: unknown mesh format '{}' (expected .obj, .ply, .stl, .off, .glb or .gltf)",
                          path.string(), extension));
}

Mesh read_mesh(const std::filesystem::path& path, const ReadOptions& options) {
  const FileFormat format = format_from_path(path);
  const io::FileBytes file(path);
  const std::string_view bytes = file.bytes();
  const std::string name = path.string();
  switch (format) {
    case FileFormat::Obj: return read_obj(bytes, name);
    case FileFormat::Ply: return read_ply(bytes, name);
    case FileFormat::Stl: return read_stl(bytes, name, options);
    case FileFormat::Off: return read_off(bytes, name);
    // External buffers and images are found beside the file (glTF 2.0, 3.2: relative URIs).
    case FileFormat::Glb:
    case FileFormat::Gltf: {
      const std::filesystem::path folder = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
      return read_gltf(bytes, name, folder);
    }
  }
  throw Error("unreachable");
}

void write_mesh(const std::filesystem::path& path, const Mesh& mesh, const WriteOptions& options) {
  const FileFormat format = format_from_path(path);
  // glTF may write two files (.gltf and its .bin), each atomically: it calls write_atomically itself.
  if (format == FileFormat::Glb || format == FileFormat::Gltf)
    return io::write_gltf(path, mesh, options, format == FileFormat::Glb);
  io::write_atomically(path, [&](io::Writer& out) {
    switch (format) {
      case FileFormat::Obj: io::write_obj(out, mesh, path); break;
      case FileFormat::Ply: io::write_ply(out, mesh, options); break;
      case FileFormat::Stl: io::write_stl(out, mesh, options); break;
      case FileFormat::Off: io::write_off(out, mesh); break;
      case FileFormat::Glb:
      case FileFormat::Gltf: break;  // handled above
    }
  });
}

}  // namespace nk
