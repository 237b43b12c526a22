// Flat caps of closed vessel surfaces as openings. A model capped by its tool (SimVascular's caps, a
// VMTK-capped surface, the planar cuts where an atlas part ends) closes each vessel end with a flat
// disc. The end of such a vessel is the disc's centre, but the medial axis stops one radius short of
// it and fans out into the disc's rim, whose corners look like branches. Taken away, each disc leaves a
// boundary loop, which the centerline stage treats as an open end: lines run to its centre, and the
// widest one is the inlet.
//
// A cap is a connected region of coplanar triangles (normals within max_angle_deg of the region's
// first, every vertex within plane_tolerance of its plane) that is disc-like (perimeter² ≤
// max_roundness · 4π·area, 1 for a circle) and meets the wall at an edge (the wall triangles along
// its rim turn by at least min_rim_angle_deg on average): a flat patch of a smoothed wall fails the
// last test, a strip along a wall the roundness test.
#pragma once

#include <cstddef>

#include "segmentation/surface.h"

namespace hepaflow {

struct FlatCapOptions {
  double max_angle_deg = 2.0;
  double plane_tolerance = 1e-3;  // fraction of the cap's equivalent radius
  double max_roundness = 2.0;
  double min_rim_angle_deg = 45.0;
  std::size_t min_triangles = 8;
};

// `mesh` with the triangles of its flat caps removed; `n_caps` receives how many were removed.
TriangleMesh open_flat_caps(const TriangleMesh& mesh, const FlatCapOptions& options, std::size_t& n_caps);

}  // namespace hepaflow
