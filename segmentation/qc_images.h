// Quality-control pictures of a segmentation: axial, coronal and sagittal slices of the volume with
// each structure's mask overlaid in its own colour, a legend naming the structures, and a cross at
// the point the slices pass through. Displayed the radiological way (patient's left on the picture's
// right; anterior and superior up), with square pixels in mm whatever the voxel spacing.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "segmentation/volume_io.h"

namespace hepaflow {

struct QcOverlay {
  std::string name;            // shown in the legend
  const Mask* mask = nullptr;  // on the volume's grid
};

// Writes `<folder>/<prefix>axial.png`, `...coronal.png` and `...sagittal.png` through `through_mm`
// (LPS; clamped into the volume), with intensities `window_lo`..`window_hi` mapped to black..white.
// Returns the files written.
std::vector<std::filesystem::path> write_qc_images(const std::filesystem::path& folder,
                                                   const std::string& prefix, const Volume& volume,
                                                   const std::vector<QcOverlay>& overlays,
                                                   const std::array<double, 3>& through_mm, double window_lo,
                                                   double window_hi);

// Where the QC slices should cross (LPS): the median voxel, axis by axis, of the smallest non-empty
// overlay mask (the volume's centre if all are empty). A median is the coordinate of one of its
// voxels, so each of the three slices cuts that structure, however small, curved or scattered; the
// centre of the masks' box, or of the volume, may miss a small vessel tree while the liver around it
// fills the picture.
std::array<double, 3> qc_crossing_mm(const std::vector<QcOverlay>& overlays, const ImageGeometry& geometry);

// The LPS position of the volume's centre.
std::array<double, 3> volume_centre_mm(const ImageGeometry& geometry);

}  // namespace hepaflow
