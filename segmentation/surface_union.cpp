#include "segmentation/surface_union.h"

#include <vtkImageData.h>
#include <vtkImageStencilData.h>
#include <vtkPolyDataToImageStencil.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "pipeline/error.h"
#include "segmentation/mesh_polydata.h"
#include "segmentation/threshold.h"

namespace hepaflow {

void SurfaceUnionOptions::check() const {
  require(std::isfinite(voxel_mm) && voxel_mm > 0.0,
          "the union's voxel size must be a positive number of mm");
  require(max_voxels >= 1.0, "the union's voxel limit must be at least 1");
  surface.check();
}

TriangleMesh surface_union(const std::vector<TriangleMesh>& parts, const SurfaceUnionOptions& options,
                           const std::string& item) {
  options.check();
  std::array<double, 3> lo{std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
                           std::numeric_limits<double>::max()};
  std::array<double, 3> hi{std::numeric_limits<double>::lowest(), std::numeric_limits<double>::lowest(),
                           std::numeric_limits<double>::lowest()};
  for (const TriangleMesh& part : parts) {
    for (const auto& v : part.vertices_mm) {
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], v[a]);
        hi[a] = std::max(hi[a], v[a]);
      }
    }
  }
  require(lo[0] <= hi[0], "", item, "the parts have no vertices");
  // Two voxels of background around the parts.
  Mask mask;
  double n_voxels = 1.0;
  for (int a = 0; a < 3; ++a) {
    mask.geometry.origin_mm[a] = lo[a] - 2.0 * options.voxel_mm;
    mask.geometry.spacing_mm[a] = options.voxel_mm;
    mask.geometry.size[a] = static_cast<std::size_t>(std::ceil((hi[a] - lo[a]) / options.voxel_mm)) + 5;
    n_voxels *= static_cast<double>(mask.geometry.size[a]);
  }
  require(n_voxels <= options.max_voxels, "", item,
          "uniting the parts at " + std::to_string(options.voxel_mm) + " mm needs " +
              std::to_string(n_voxels) + " voxels, above the limit of " + std::to_string(options.max_voxels) +
              ": choose larger voxels");
  mask.voxels.assign(mask.geometry.n_voxels(), 0);
  const auto& g = mask.geometry;
  for (const TriangleMesh& part : parts) {
    auto stencil = vtkSmartPointer<vtkPolyDataToImageStencil>::New();
    stencil->SetInputData(to_polydata(part));
    stencil->SetOutputOrigin(g.origin_mm.data());
    stencil->SetOutputSpacing(g.spacing_mm.data());
    stencil->SetOutputWholeExtent(0, static_cast<int>(g.size[0]) - 1, 0, static_cast<int>(g.size[1]) - 1, 0,
                                  static_cast<int>(g.size[2]) - 1);
    stencil->Update();
    vtkImageStencilData* data = stencil->GetOutput();
    for (int k = 0; k < static_cast<int>(g.size[2]); ++k) {
      for (int j = 0; j < static_cast<int>(g.size[1]); ++j) {
        int iter = 0;
        int r1 = 0, r2 = 0;
        while (data->GetNextExtent(r1, r2, 0, static_cast<int>(g.size[0]) - 1, j, k, iter) != 0) {
          for (int i = r1; i <= r2; ++i)
            mask.voxels[g.linear_idx(static_cast<std::size_t>(i), static_cast<std::size_t>(j),
                                     static_cast<std::size_t>(k))] = 1;
        }
      }
    }
  }
  // Islands of the parts (a few triangles' worth inside or beside a vessel) would leave cavities and
  // stray shells: the union is the solid largest piece.
  fill_holes(mask);
  keep_components_by_size(mask, true, 0);
  return extract_surface(mask, options.surface, item);
}

}  // namespace hepaflow
