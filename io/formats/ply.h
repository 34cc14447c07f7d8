// PLY point clouds: the vertex element's x y z (float or double) from ascii,
// binary_little_endian or binary_big_endian files; every other property, list properties
// and other elements (faces, ...) are skipped by their declared types. Like the PCD
// reader, the header's counts are checked against the file size before any allocation.
#pragma once

#include <cstdint>
#include <string>

#include "io/formats/pcd_header.h"  // FormatError
#include "stages/types.h"

namespace roomex::io {

struct PlyCloud {
  Cloud::Ptr points;                   // finite vertices, unorganized (height 1)
  std::uint64_t vertices_in_file = 0;  // the vertex element's count
  std::uint64_t dropped_nonfinite = 0; // NaN or infinite vertices left out
};

// Throws FormatError("<path>: ...") on a malformed file, naming the header line or the
// vertex; std::runtime_error when the file cannot be read.
PlyCloud ReadPly(const std::string& path);

// Writes x y z (float) of every point as binary_little_endian, through a temporary file
// and a rename. Throws std::runtime_error.
void WritePlyBinary(const std::string& path, const Cloud& cloud);

}  // namespace roomex::io
