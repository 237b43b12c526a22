// Triangle surfaces as hepaflow's geometry stages exchange them in memory: vertices in millimetres in
// the LPS frame, triangles as vertex-index triples. `import` produces them from files
// (surface_import.cpp); segment writes them as STL and centerlines reads them in any format, so every
// producer keeps to these units, this frame and a consistent orientation.
#pragma once

#include <array>
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "graph/network.h"  // LengthUnit

namespace hepaflow {

struct TriangleMesh {
  std::vector<std::array<double, 3>> vertices_mm;  // LPS millimetres
  std::vector<std::array<int, 3>> triangles;       // indices into vertices_mm, consistently oriented
};

struct ImportOptions {
  bool ras = false;                           // the file is in RAS (3D Slicer's default): flip x and y
  LengthUnit unit = LengthUnit::kMillimetre;  // the file's length unit
  bool repair = true;                         // fill small holes, split non-manifold vertices
  // Vertices closer than this fraction of the bounding-box diagonal are one vertex: STL stores every
  // triangle's corners separately, and parts exported by different tools meet only up to rounding.
  double merge_tolerance = 1e-6;
  // With repair, a hole is filled when its boundary is at most this fraction of the bounding-box
  // diagonal long (a few missing triangles); a longer boundary is a real opening and is refused.
  double max_hole_fraction = 0.3;

  template <class Fields>
  void fields(Fields& f) {
    f("ras", ras, "the surface is in RAS coordinates (3D Slicer's default); convert to LPS");
    f("units", unit, "length unit of the surface file");
    f("repair", repair, "repair what is safe to repair (small holes, non-manifold vertices)");
    f("merge_tolerance", merge_tolerance,
      "vertices closer than this fraction of the bounding-box diagonal are merged");
    f("max_hole_fraction", max_hole_fraction,
      "largest hole repaired, as boundary length over the bounding-box diagonal");
  }
  // Throws Error for a tolerance outside [0, 1e-3] or a hole fraction outside [0, 10].
  void check() const;
};

// What import did, for the summary line and for tests. Counts refer to the merged mesh.
struct ImportReport {
  std::size_t n_parts = 0;               // meshes read (a file may hold several)
  std::size_t n_input_vertices = 0;      // as stored in the files
  std::size_t n_input_triangles = 0;     // after triangulating polygons and strips
  std::size_t n_vertices_merged = 0;     // input vertices that coincided with an earlier one
  std::size_t n_degenerate_removed = 0;  // faces with a repeated vertex or zero area
  std::size_t n_duplicates_removed = 0;  // faces repeating another face's vertices
  std::size_t n_nonmanifold_split = 0;   // vertices duplicated to make the surface manifold
  std::size_t n_holes_filled = 0;        // boundary loops closed by repair
  std::size_t n_boundary_loops = 0;      // boundary loops left open (only with allow_open)
  std::size_t n_faces_flipped = 0;       // faces whose orientation was reversed
  std::size_t n_components = 0;          // connected components of the result
  std::size_t n_self_intersections = 0;  // pairs of faces that cross (overlapping parts, folds)
  std::vector<std::string> notes;        // decisions worth a log line (frame, units, repairs)
};

// Reads STL, OBJ, PLY, OFF (assimp) or VTK/VTP (VTK) into one merged, de-duplicated, consistently
// oriented mesh with degenerate faces removed, converted to LPS mm. A mesh that is not a closed
// 2-manifold after safe repairs is refused with an Error naming the file and the problem, unless
// `allow_open` (centerlines accept open-ended vessel surfaces; boundary loops are then their ends).
// A frame declared in the file (3D Slicer writes "SPACE=RAS" or "SPACE=LPS" into STL/OBJ/PLY/VTK
// headers and VTP field data) overrides `options.ras`, and a VTP LengthUnit field overrides
// `options.unit`; either is reported on stderr.
TriangleMesh import_surface(const std::filesystem::path& file, const ImportOptions& options,
                            bool allow_open = false);

// The same for several files (or parts) merged into one surface: vertices shared between files
// within the merge tolerance become one vertex, so parts exported separately are stitched together.
// Fills `report` when given.
TriangleMesh import_surfaces(const std::vector<std::filesystem::path>& files, const ImportOptions& options,
                             bool allow_open = false, ImportReport* report = nullptr);

// Binary STL, written atomically, with "SPACE=LPS" in its header (3D Slicer reads that).
void write_stl(const std::filesystem::path& file, const TriangleMesh& mesh);

// Binary STL (.stl) or VTK XML polydata (.vtp, with SPACE=LPS and LengthUnit=mm field data), by the
// extension; written atomically. Any other extension is an Error.
void write_surface(const std::filesystem::path& file, const TriangleMesh& mesh);

// Refuses a surface that cannot be a vessel surface in mm: a vertex coordinate that is not finite or
// lies beyond kMaxCoordinateMm of the scanner's origin, or a bounding box wider than kMaxExtentMm (a
// file in µm or m read as mm, or a corrupt one). Every later step (repair, Delaunay) would otherwise
// work on numbers it cannot represent or on a grid of the wrong scale. An Error naming `file` and the
// vertex.
inline constexpr double kMaxCoordinateMm = 1e5;  // 100 m
inline constexpr double kMaxExtentMm = 1e4;      // 10 m: a whole body is 2 m
void require_vessel_scale(const TriangleMesh& mesh, const std::filesystem::path& file);

// Signed volume enclosed by a closed, consistently oriented mesh, mm³ (positive for outward normals):
// V = Σ_t a·(b × c) / 6 over triangles (a, b, c) — the divergence theorem applied to the position field.
double signed_volume_mm3(const TriangleMesh& mesh);

// Total area, mm²: Σ_t |(b − a) × (c − a)| / 2.
double surface_area_mm2(const TriangleMesh& mesh);

// An Error naming `file` unless the closed `mesh` encloses a volume: a surface of area S encloses at
// most S^1.5 / (6 sqrt(pi)), and one a million times flatter than that sphere (a lone triangle, a fin
// of two coincident sheets, coplanar vertices) holds no lumen to find centerlines in.
void require_enclosed_volume(const TriangleMesh& mesh, const std::filesystem::path& file);

}  // namespace hepaflow
