// The counts a file's header declares, checked against its body before a reader sees it. The readers
// hepaflow uses believe the header: assimp and VTK's PLY reader make up the vertices or faces a PLY
// declares but does not hold (copies of others, or zeros), and VTK's legacy reader fills missing
// points with zeros and crashes on missing cells (VTK 9.1). Each check walks the body against the
// header and throws an Error naming the file, the element or section, and how many were declared
// and how many the file holds.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace hepaflow {

// The lines of `text`, each without its line break (a Windows "\r\n" too), as the header walks read
// them.
std::vector<std::string> split_lines(const std::string& text);

// PLY, ASCII or binary: every instance of every element the header declares must be complete, and
// the header must end (end_header). A header this walk does not understand is left to the reader.
void check_ply_element_counts(const std::filesystem::path& file);

// Legacy VTK polydata, ASCII or binary, file versions up to 5.1 (offsets and connectivity): POINTS,
// the VERTICES, LINES, POLYGONS and TRIANGLE_STRIPS sections, FIELD arrays and the POINT_DATA and
// CELL_DATA attributes (SCALARS, COLOR_SCALARS, LOOKUP_TABLE, VECTORS, NORMALS, TEXTURE_COORDINATES,
// TENSORS) must hold what their lines declare. The walk stops at METADATA and at any layout it does
// not model (string arrays, say), which VTK then reads itself; other data sets are left to the reader.
void check_legacy_vtk_counts(const std::filesystem::path& file);

}  // namespace hepaflow
