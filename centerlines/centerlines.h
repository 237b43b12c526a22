// The centerline stage: from a vessel surface to one centerline per outlet, each from the inlet to
// that outlet (shared trunks repeated, the VMTK convention), with the maximum inscribed sphere radius
// at every point. The method is VMTK's (Antiga et al., Med Biol Eng Comput 46:1097, 2008): internal
// Voronoi diagram (voronoi.h), minimal paths of ∫ 1/R ds (paths.h), ends from open boundary loops or
// skeleton tips (endpoints.h), resampling and smoothing (resample.h). Lengths in mm, frame LPS.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "centerlines/resample.h"
#include "centerlines/voronoi.h"
#include "segmentation/surface.h"

namespace hepaflow {

struct CenterlineOptions {
  std::vector<double> inlet;      // seed x,y,z (mm, LPS) near the inlet; empty: the largest end
  std::filesystem::path outlets;  // CSV with columns x_mm,y_mm,z_mm; empty: every other end
  double step_mm = 0.5;           // spacing of the output points
  double smoothing_radii = 0.5;   // half-width of the position smoothing, in local radii
  // Radius = distance to the wall (triangles) after smoothing; off: the Voronoi (Delaunay circumsphere)
  // radii interpolated along the path, VMTK's MaximumInscribedSphereRadius. Off by default: on
  // marching-cubes surfaces the nearest triangle sits in the dents of the residual staircase, which
  // makes the wall distance a fraction of a voxel short, a large error on vessels a few voxels wide.
  bool radius_from_surface = false;
  // Extend lines to the centres of open (VMTK's AppendEndPoints) and closed ends.
  bool append_end_points = true;
  double tip_coverage_radii = 1.5;  // closed surfaces: a branch covers the skeleton within this many radii
  // Closed ends: beyond where its widened sphere covers the tip, a line goes on along the skeleton while
  // the spheres keep this fraction of their radius (to the end's centre; see closed_end).
  double closed_end_radius_fraction = 0.9;
  double tip_min_branch_radii = 2.0;  // closed surfaces: shortest branch counted as an outlet, in radii
  bool exact_inside_test = true;      // confirm internal Voronoi vertices by ray parity (else VMTK's test)
  bool flat_caps_as_openings = true;  // closed surfaces: flat end caps become openings (flat_caps.h)
  // Closed surfaces without --inlet: the inlet moves to the end of the widest vessel that faces the
  // smaller part of the tree, leaving out what lies beyond it when that is at most
  // max_tributary_share of the lines' length (trunk.h).
  bool inlet_at_trunk = true;
  double max_tributary_share = 0.2;

  template <class Fields>
  void fields(Fields& f) {
    f("inlet", inlet, "seed point x,y,z (mm, LPS) near the inlet; default: the largest end");
    f("outlets", outlets, "CSV file of outlet points (columns x_mm,y_mm,z_mm); default: detect them");
    f("step_mm", step_mm, "spacing of the centerline points, mm");
    f("smoothing_radii", smoothing_radii, "half-width of the position smoothing, in local radii (0: none)");
    f("radius_from_surface", radius_from_surface,
      "set the radius to the distance to the wall after smoothing (else interpolate the Voronoi radii)");
    f("append_end_points", append_end_points, "extend centerlines to the centres of open and closed ends");
    f("closed_end_radius_fraction", closed_end_radius_fraction,
      "closed ends: a line goes on along the skeleton while its spheres keep this fraction of their radius");
    f("tip_coverage_radii", tip_coverage_radii,
      "closed surfaces: a branch covers the Voronoi skeleton within this many radii of it");
    f("flat_caps_as_openings", flat_caps_as_openings,
      "closed surfaces: take flat end caps (SimVascular, VMTK, planar cuts) as openings, so that lines end "
      "at "
      "their centres");
    f("exact_inside_test", exact_inside_test,
      "confirm each internal Voronoi vertex by ray parity (off: VMTK's normal test alone, faster)");
    f("tip_min_branch_radii", tip_min_branch_radii,
      "closed surfaces: shortest side branch taken as an outlet, in radii of its parent");
    f("inlet_at_trunk", inlet_at_trunk,
      "closed surfaces without --inlet: start the lines at the end of the widest vessel that faces the "
      "smaller part of the tree");
    f("max_tributary_share", max_tributary_share,
      "inlet_at_trunk: most of the lines' length that may be left out beyond the trunk's end (0-1)");
  }
  // Throws Error for an inlet that is not 3 numbers, a non-positive step, a negative smoothing, a
  // coverage not above 1, a minimum branch below the coverage, a closed-end fraction outside (0, 1] or a
  // tributary share outside [0, 1).
  void check() const;
};

struct Centerline {
  int outlet_idx = 0;  // index into CenterlineResult::outlets_mm
  Polyline line;       // from the inlet to the outlet
};

struct CenterlineTimings {
  VoronoiTimings voronoi;
  double surface_s = 0.0;    // capping and the AABB trees
  double endpoints_s = 0.0;  // inlet and outlet detection, and the inlet's minimal-path tree
  double paths_s = 0.0;      // wall checks of the minimal paths (and searches again if one fails)
  double resample_s = 0.0;   // resampling, smoothing, radii
};

struct CenterlineResult {
  Point3 inlet_mm{};                    // where the lines start
  std::vector<Point3> outlets_mm;       // where each line ends
  std::vector<Centerline> centerlines;  // one per outlet, in outlet order
  std::size_t n_voronoi_vertices = 0;
  std::size_t n_voronoi_edges = 0;
  std::size_t n_open_ends = 0;
  std::size_t n_closed_ends = 0;      // skeleton tips taken as ends
  std::size_t n_flat_caps = 0;        // flat caps of a closed surface taken as openings
  std::vector<std::string> warnings;  // also printed: a far --inlet seed, ends dropped at the inlet
  CenterlineTimings timings;
};

// The centerlines of `surface` (a closed or open-ended oriented manifold, LPS mm). `surface_file`
// only names the surface in errors. An outlet that cannot be reached from the inlet inside the
// surface is an Error naming it.
CenterlineResult compute_centerlines(const TriangleMesh& surface, const CenterlineOptions& options,
                                     const std::filesystem::path& surface_file = {});

// Writes the polylines (point array MaximumInscribedSphereRadius in mm; cell arrays CenterlineIds and
// OutletIndex, both the outlet index) to a .vtp with SPACE=LPS, atomically.
void write_centerlines_vtp(const std::filesystem::path& file, const CenterlineResult& result);

// Reads a surface for the stage (any format `import` reads; open ends allowed).
TriangleMesh read_centerline_surface(const std::filesystem::path& file, const ImportOptions& options);

// The driver: reads `surface_file`, computes, writes `output_file` and records the run in the
// manifest of the output's folder.
void run_centerlines(const std::filesystem::path& surface_file, const std::filesystem::path& output_file,
                     const CenterlineOptions& options, const ImportOptions& import_options);

}  // namespace hepaflow
