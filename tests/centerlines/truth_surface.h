// The phantom's vessel surfaces, the input of the tests that run the centerline stage on the phantom:
// the surface of a truth mask, extracted as the segment stage does (flying edges and windowed-sinc
// smoothing, segmentation/surface_extraction.h), and the exact surface of the truth tubes.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "graph/network.h"
#include "phantom/phantom.h"
#include "segmentation/surface_extraction.h"
#include "segmentation/volume_io.h"
#include "tests/centerlines/truth_tubes.h"

namespace hepaflow::test {

// A phantom made for a test in a folder of its own: ctest runs a file's cases side by side, one process
// each, so the folder is named by the test, the process and the case. The caller removes it.
struct TestPhantom {
  std::filesystem::path folder;  // what make_phantom wrote
  double voxel_mm = 0.0;         // the voxel size (the first axis' if anisotropic)
  Network truth;                 // the truth network of `tree`
};
inline TestPhantom make_test_phantom(const std::string& test_name, double size, std::uint64_t seed,
                                     const std::string& tree, std::vector<double> voxel_size_mm = {0.8}) {
  TestPhantom phantom;
  phantom.folder =
      std::filesystem::temp_directory_path() /
      ("hepaflow_" + test_name + "_" + std::to_string(::getpid()) + "_" + tree + "_" + std::to_string(size) +
       "_" + std::to_string(seed) + "_" + std::to_string(voxel_size_mm.back()));
  std::filesystem::remove_all(phantom.folder);
  PhantomOptions options;
  options.size = size;
  options.seed = seed;
  options.voxel_size_mm = std::move(voxel_size_mm);
  make_phantom(options, phantom.folder);
  phantom.voxel_mm = options.voxel_size_mm.front();
  phantom.truth = read_network(phantom.folder / "truth" / (tree + ".network.json"));
  return phantom;
}

// `phantom_folder` is what make_phantom wrote; `tree` is "portal_vein" or "hepatic_artery".
inline TriangleMesh truth_mask_surface(const std::filesystem::path& phantom_folder, const std::string& tree,
                                       const SurfaceOptions& options = {}) {
  const LabelMap labels = read_label_map(phantom_folder / "truth" / (tree + ".mask.nii.gz"));
  Mask mask;
  mask.geometry = labels.geometry;
  mask.voxels.reserve(labels.voxels.size());
  for (std::int32_t label : labels.voxels) mask.voxels.push_back(label != 0 ? 1 : 0);
  return extract_surface(mask, options, tree);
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
