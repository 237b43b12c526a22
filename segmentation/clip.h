// Clipping a vessel structure to the neighbourhood of an organ: a portal-vein label from CT holds the
// splenic and superior mesenteric veins outside the liver, whose ends are not the liver's outlets and
// whose trunk end is not its inlet. The part of the vessel within `margin_mm` of the tissue mask is
// kept, and its surface is cut open where it leaves that neighbourhood, along the level set
// {distance to the tissue = margin}: each cut is a boundary loop, which the centerline stage takes as
// an open end (the widest, the portal trunk at the hilum, as the inlet).
#pragma once

#include <string>

#include "segmentation/surface.h"
#include "segmentation/surface_extraction.h"
#include "segmentation/volume_io.h"

namespace hepaflow {

struct ClipSpec {
  std::string tissue;       // the structure whose neighbourhood is kept ("liver")
  double margin_mm = 10.0;  // how far outside the tissue mask the vessel is kept, mm
};

// Euclidean distance (mm) from each voxel centre to the nearest voxel of `tissue` (0 inside it), on
// the tissue's grid (ITK's signed Maurer distance map, in physical units).
Volume distance_to_mask_mm(const Mask& tissue);

// Trilinear interpolation of `field` at an LPS point (outside the grid: the nearest border value).
double sample_trilinear(const Volume& field, const std::array<double, 3>& point_mm);

// The voxels of `mask` whose distance is at most `limit_mm` (same grid as `distance`).
Mask mask_within(const Mask& mask, const Volume& distance, double limit_mm);

// Cuts the closed `surface` along {distance = margin_mm} (trilinear distance at the vertices, VTK's
// vtkClipPolyData) and keeps the largest connected piece on the near side: an open surface whose
// boundary loops are the cuts. An Error naming `item` when nothing lies within the margin.
TriangleMesh clip_surface(const TriangleMesh& surface, const Volume& distance, double margin_mm,
                          const std::string& item);

// A clipped structure: the mask within the margin (its largest connected part) and the surface
// cut open at the margin.
struct ClippedStructure {
  Mask mask;
  TriangleMesh surface;
  std::size_t n_open_ends = 0;  // boundary loops of the surface: where the vessel leaves the margin
};

// Clips `mask` to `clip.margin_mm` of `tissue` (same grid). The surface is extracted from the mask
// a few voxels beyond the margin, so that the cut runs through its smoothed wall and not through the
// staircase where the mask ends, then cut at the margin. Errors name `item`.
ClippedStructure clip_structure(const Mask& mask, const Mask& tissue, const ClipSpec& clip,
                                const SurfaceOptions& surface_options, const std::string& item);

// Number of boundary loops (open ends) of a surface.
std::size_t count_boundary_loops(const TriangleMesh& mesh);

}  // namespace hepaflow
