// Volumes in memory and on disk. A volume is a voxel grid with its place in the patient:
//
//   x_LPS_mm = origin_mm + direction · diag(spacing_mm) · (i, j, k)
//
// (the DICOM/ITK convention; `direction` holds the image axes as columns, in LPS). Files are read and
// written through ITK, which converts NIfTI's RAS to LPS, so every volume in hepaflow is in LPS mm.
// Voxels are stored with i fastest, then j, then k. No ITK types appear here: the heavy headers stay
// in volume_io.cpp.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <vector>

namespace hepaflow {

struct ImageGeometry {
  std::array<std::size_t, 3> size{0, 0, 0};         // voxels along i, j, k
  std::array<double, 3> spacing_mm{1.0, 1.0, 1.0};  // distance between voxel centres along i, j, k
  std::array<double, 3> origin_mm{0.0, 0.0, 0.0};   // LPS position of the centre of voxel (0, 0, 0)
  std::array<double, 9> direction{1, 0, 0, 0, 1, 0, 0, 0, 1};  // row-major 3×3; column c = axis c in LPS

  std::size_t n_voxels() const { return size[0] * size[1] * size[2]; }
  std::size_t linear_idx(std::size_t i, std::size_t j, std::size_t k) const {
    return i + size[0] * (j + size[1] * k);
  }
  // LPS mm of a (possibly fractional) index.
  std::array<double, 3> physical_from_index(const std::array<double, 3>& index) const;
  // The continuous index of an LPS point (inverse of the above; the direction need not be orthogonal).
  std::array<double, 3> index_from_physical(const std::array<double, 3>& point_mm) const;
  // The voxel whose centre is nearest to `point_mm`, or false when it lies outside the grid.
  bool nearest_voxel(const std::array<double, 3>& point_mm, std::array<std::size_t, 3>& voxel) const;
  // Voxel volume in mm³ (|det| of direction · diag(spacing)).
  double voxel_volume_mm3() const;
};

// Same grid (size equal; spacing, origin and direction equal within `tolerance_mm` / 1e-6).
bool same_grid(const ImageGeometry& a, const ImageGeometry& b, double tolerance_mm = 1e-4);

template <class T>
struct Image {
  ImageGeometry geometry;
  std::vector<T> voxels;  // geometry.n_voxels() values, i fastest
};

using Volume = Image<float>;           // intensities (CT: Hounsfield units)
using LabelMap = Image<std::int32_t>;  // integer labels (0 = background)
using Mask = Image<std::uint8_t>;      // 1 inside, 0 outside

// The smallest index box [lo, hi] (inclusive) holding every non-zero voxel of `mask`, or none when the
// mask is empty.
struct VoxelBox {
  std::array<std::size_t, 3> lo{0, 0, 0};
  std::array<std::size_t, 3> hi{0, 0, 0};
};
std::optional<VoxelBox> nonzero_box(const Mask& mask);

// Reads a 3-D scalar volume: NIfTI (.nii, .nii.gz, .hdr/.img), NRRD (.nrrd, .nhdr), MetaImage
// (.mha, .mhd), one DICOM file (.dcm), or a folder holding one DICOM series (slices ordered by their
// position along the slice normal, not by file name). Any pixel type is converted to float. An Error
// names the file and the problem when it is missing, empty, corrupt, not 3-D, not scalar, or a folder
// with no or several DICOM series.
Volume read_volume(const std::filesystem::path& file);

// The same for a label map (a segmentation exported from 3D Slicer, a dataset's vessel labels): an
// Error when a voxel value is not an integer.
LabelMap read_label_map(const std::filesystem::path& file);

// Writes a mask (uint8) atomically in the format the extension names (.nii.gz, .nrrd, .mha...).
void write_mask(const std::filesystem::path& file, const Mask& mask);

// Writes a volume (float) atomically, e.g. for synthetic data and tests.
void write_volume(const std::filesystem::path& file, const Volume& volume);

}  // namespace hepaflow
