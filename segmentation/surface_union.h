// The union of several closed surfaces that overlap (a vessel tree delivered as intersecting parts,
// such as the SPL liver atlas' main, left and right portal veins): each part is voxelised on one grid
// (VTK's vtkPolyDataToImageStencil, inside by ray parity, so that a part's orientation and its own
// islands do not matter), the voxels are OR-ed, cavities filled and the largest connected piece kept
// (the parts' small islands are no part of the tree), and the surface of the union is extracted as from a
// segmentation mask (segmentation/surface_extraction.h). The result is closed and oriented outward by
// construction; its accuracy is the voxel size's (radii within about half a voxel).
#pragma once

#include <string>
#include <vector>

#include "segmentation/surface.h"
#include "segmentation/surface_extraction.h"

namespace hepaflow {

struct SurfaceUnionOptions {
  double voxel_mm = 0.3;    // edge of the voxels the parts are united on, mm
  double max_voxels = 4e8;  // a bigger grid is refused (the estimate is in the message)
  SurfaceOptions surface;   // smoothing of the union's surface

  void check() const;
};

// An Error naming `item` when there is nothing inside any part.
TriangleMesh surface_union(const std::vector<TriangleMesh>& parts, const SurfaceUnionOptions& options,
                           const std::string& item);

}  // namespace hepaflow
