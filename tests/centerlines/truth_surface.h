// The phantom's vessel surfaces, the input of the tests that run the centerline stage on the phantom:
// the surface of a truth mask, extracted as the segment stage does (flying edges and windowed-sinc
// smoothing, segmentation/surface_extraction.h), and the exact surface of the truth tubes.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "segmentation/surface_extraction.h"
#include "segmentation/volume_io.h"
#include "tests/centerlines/truth_tubes.h"

namespace hepaflow::test {

// `phantom_folder` is what make_phantom wrote; `tree` is "portal_vein" or "hepatic_artery".
inline TriangleMesh truth_mask_surface(const std::filesystem::path& phantom_folder, const std::string& tree) {
  const LabelMap labels = read_label_map(phantom_folder / "truth" / (tree + ".mask.nii.gz"));
  Mask mask;
  mask.geometry = labels.geometry;
  mask.voxels.reserve(labels.voxels.size());
  for (std::int32_t label : labels.voxels) mask.voxels.push_back(label != 0 ? 1 : 0);
  return extract_surface(mask, SurfaceOptions{}, tree);
}

// The zero set of the signed distance to the truth network's tubes, sampled every `voxel_mm` and
// contoured without smoothing: the phantom's exact surface up to the contour's interpolation (under
// h²/(8r), 0.05 mm for a 1.5 mm tube at 0.8 mm, between samples).
inline TriangleMesh truth_tube_surface(const Network& truth, double voxel_mm, const std::string& tree) {
  const SampledDistance distance = truth_tube_distance(truth, voxel_mm);
  Volume field;  // minus the distance: inside is above the level
  field.geometry.size = distance.size;
  field.geometry.spacing_mm = distance.spacing_mm;
  field.geometry.origin_mm = distance.origin_mm;
  field.voxels.reserve(distance.distance_mm.size());
  for (float d : distance.distance_mm) field.voxels.push_back(-d);
  SurfaceOptions options;
  options.smoothing_iterations = 0;
  return extract_isosurface(field, 0.0, options, tree + " truth tubes");
}

}  // namespace hepaflow::test
