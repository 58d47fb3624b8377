// Reading and writing meshes: OBJ, PLY (ASCII, binary little/big endian), STL (ASCII, binary), OFF,
// glTF 2.0 (.glb binary, .gltf JSON with embedded or external buffers).
//
// Readers fill an nk::Mesh with everything the file holds (see mesh.hpp); writers store back
// what their format can hold. Errors are nk::Error with the place: "FILE:LINE: what" for text,
// "FILE: byte N: what" for binary. Writers write a temporary file in the target folder and
// rename it, so a failed write never leaves a partial file. Details per format: docs/io.md.
#pragma once

#include <filesystem>
#include <string>

#include "normalkit/mesh.hpp"

namespace nk {

enum class FileFormat { Obj, Ply, Stl, Off, Glb, Gltf };

// From the file extension (case-insensitive: .obj .ply .stl .off .glb .gltf); nk::Error otherwise.
FileFormat format_from_path(const std::filesystem::path& path);

struct ReadOptions {
  // STL is a triangle soup: weld corners into shared vertices on read. Off: three vertices per
  // triangle, as stored.
  bool weld_stl = true;
  // Weld tolerance for STL, relative to the bounding-box diagonal; 0 = bitwise-identical
  // positions only.
  double stl_weld_tolerance = 0.0;
};

enum class PlyEncoding { Ascii, BinaryLittleEndian, BinaryBigEndian, SameAsInput };

struct WriteOptions {
  // PLY: encoding of the output. SameAsInput uses Mesh's recorded input encoding when known,
  // else binary little endian.
  PlyEncoding ply_encoding = PlyEncoding::SameAsInput;
  // STL: binary (default) or ASCII.
  bool stl_ascii = false;
  // .gltf: the binary data in a data: URI inside the JSON instead of a NAME.bin file beside it.
  // (.glb always holds it in its BIN chunk.)
  bool gltf_embed_buffers = false;
};

Mesh read_mesh(const std::filesystem::path& path, const ReadOptions& options = {});
void write_mesh(const std::filesystem::path& path, const Mesh& mesh, const WriteOptions& options = {});

// Per format, from memory (used by the fuzz targets and tests). `name` is the file name used in
// error messages.
Mesh read_obj(std::string_view bytes, const std::string& name);
Mesh read_ply(std::string_view bytes, const std::string& name);
Mesh read_stl(std::string_view bytes, const std::string& name, const ReadOptions& options = {});
Mesh read_off(std::string_view bytes, const std::string& name);
// glTF 2.0, binary (GLB, recognised by its "glTF" magic) or JSON. External files (buffers, images)
// are looked up in base_directory; empty: the document must be self-contained (GLB BIN chunk,
// data: URIs). Details: docs/io-gltf.md.
Mesh read_gltf(std::string_view bytes, const std::string& name, const std::filesystem::path& base_directory = {});

}  // namespace nk
