#include "tests/centerlines/truth_tubes.h"

#include <algorithm>
#include <cmath>

#include "phantom/rasterizer.h"

namespace hepaflow::test {

SampledDistance truth_tube_distance(const Network& network, double voxel_mm) {
  const double margin_mm = 2.0 * voxel_mm;
  AxisBox box{Eigen::Vector3d::Constant(INFINITY), Eigen::Vector3d::Constant(-INFINITY)};
  for (const Vessel& v : network.vessels) {
    for (const CenterlinePoint& p : v.points) {
      const Eigen::Vector3d x(p.position.data());
      box.min_mm = box.min_mm.cwiseMin(x - Eigen::Vector3d::Constant(p.radius + margin_mm));
      box.max_mm = box.max_mm.cwiseMax(x + Eigen::Vector3d::Constant(p.radius + margin_mm));
    }
  }
  const ImageGrid grid = grid_covering(box, Eigen::Vector3d::Constant(voxel_mm), Eigen::Matrix3d::Identity());
  SampledDistance field;
  field.distance_mm.assign(grid.n_voxels(), static_cast<float>(margin_mm));
  rasterize_tubes(grid, network, margin_mm, field.distance_mm);
  for (int a = 0; a < 3; ++a) {
    field.size[a] = static_cast<std::size_t>(grid.size[a]);
    field.spacing_mm[a] = grid.spacing_mm[a];
    field.origin_mm[a] = grid.origin_mm[a];
  }
  return field;
}

}  // namespace hepaflow::test
