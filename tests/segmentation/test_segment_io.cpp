// Volume I/O of the segment stage against ITK's own geometry and the NIfTI standard: the same volume
// written by ITK as NIfTI, NRRD, MetaImage and a DICOM series (slice files named out of order) reads
// back with the same voxels at the same LPS positions; a NIfTI written byte by byte with an oblique
// RAS sform puts a sphere where the standard says; bad files give Errors naming the problem.
#include <gtest/gtest.h>
#include <itkGDCMImageIO.h>
#include <itkImage.h>
#include <itkImageFileWriter.h>
#include <itkImageSeriesWriter.h>
#include <itkMetaDataObject.h>
#include <itkMetaImageIO.h>
#include <itkNiftiImageIO.h>
#include <itkNrrdImageIO.h>
#include <itkVector.h>
#include <zlib.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "pipeline/error.h"
#include "segmentation/volume_io.h"

namespace hepaflow {
namespace {

namespace fs = std::filesystem;
using ShortImage = itk::Image<std::int16_t, 3>;

fs::path scratch(const std::string& name) {
  const fs::path folder = fs::temp_directory_path() / "hepaflow_test_segment_io" / name;
  fs::remove_all(folder);
  fs::create_directories(folder);
  return folder;
}

// 20×18×12 voxels, anisotropic spacing, an oblique direction (rotations about z and x), integer
// values i + 20 j + 7 k − 300 that identify each voxel.
ShortImage::Pointer test_image() {
  auto image = ShortImage::New();
  ShortImage::SizeType size;
  size[0] = 20;
  size[1] = 18;
  size[2] = 12;
  image->SetRegions(ShortImage::RegionType(size));
  ShortImage::SpacingType spacing;
  spacing[0] = 0.7;
  spacing[1] = 0.8;
  spacing[2] = 1.5;
  image->SetSpacing(spacing);
  ShortImage::PointType origin;
  origin[0] = -30.5;
  origin[1] = 12.25;
  origin[2] = 40.0;
  image->SetOrigin(origin);
  const double a = 0.3, g = 0.45;
  ShortImage::DirectionType direction;
  const double d[9] = {std::cos(g),
                       -std::sin(g),
                       0.0,
                       std::cos(a) * std::sin(g),
                       std::cos(a) * std::cos(g),
                       -std::sin(a),
                       std::sin(a) * std::sin(g),
                       std::sin(a) * std::cos(g),
                       std::cos(a)};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) direction(r, c) = d[3 * r + c];
  }
  image->SetDirection(direction);
  image->Allocate();
  for (itk::IndexValueType k = 0; k < 12; ++k) {
    for (itk::IndexValueType j = 0; j < 18; ++j) {
      for (itk::IndexValueType i = 0; i < 20; ++i) {
        image->SetPixel({{i, j, k}}, static_cast<std::int16_t>(i + 20 * j + 7 * k - 300));
      }
    }
  }
  return image;
}

template <class Image>
void write_with(const fs::path& file, Image* image, itk::ImageIOBase* io) {
  auto writer = itk::ImageFileWriter<Image>::New();
  writer->SetImageIO(io);
  writer->SetFileName(file.string());
  writer->SetInput(image);
  writer->Update();
}

// A DICOM CT series of `image`, one file per slice, with position and orientation tags per slice
// (DICOM has no 3-D geometry of its own). Files are named in a shuffled order so that reading by
// name would scramble the slices.
void write_dicom_series(const fs::path& folder, ShortImage* image, const std::string& series_uid) {
  const auto size = image->GetLargestPossibleRegion().GetSize();
  const auto& direction = image->GetDirection();
  auto io = itk::GDCMImageIO::New();
  io->KeepOriginalUIDOn();
  std::vector<itk::MetaDataDictionary> dictionaries(size[2]);
  itk::ImageSeriesWriter<ShortImage, itk::Image<std::int16_t, 2>>::DictionaryArrayType dictionary_pointers;
  std::vector<std::string> names;
  std::ostringstream orientation;
  orientation.precision(10);
  orientation << direction(0, 0) << "\\" << direction(1, 0) << "\\" << direction(2, 0) << "\\"
              << direction(0, 1) << "\\" << direction(1, 1) << "\\" << direction(2, 1);
  for (unsigned k = 0; k < size[2]; ++k) {
    itk::MetaDataDictionary& d = dictionaries[k];
    ShortImage::PointType position;
    image->TransformIndexToPhysicalPoint({{0, 0, static_cast<itk::IndexValueType>(k)}}, position);
    std::ostringstream ipp;
    ipp.precision(10);
    ipp << position[0] << "\\" << position[1] << "\\" << position[2];
    std::ostringstream spacing;
    spacing.precision(10);
    spacing << image->GetSpacing()[1] << "\\" << image->GetSpacing()[0];
    itk::EncapsulateMetaData<std::string>(d, "0008|0060", "CT");
    itk::EncapsulateMetaData<std::string>(d, "0028|0004", "MONOCHROME2");
    itk::EncapsulateMetaData<std::string>(d, "0008|0016", "1.2.840.10008.5.1.4.1.1.2");
    itk::EncapsulateMetaData<std::string>(d, "0008|0018", series_uid + ".100." + std::to_string(k + 1));
    itk::EncapsulateMetaData<std::string>(d, "0020|000d", "1.2.826.0.1.3680043.2.1125.77.1");
    itk::EncapsulateMetaData<std::string>(d, "0020|000e", series_uid);
    itk::EncapsulateMetaData<std::string>(d, "0020|0052", "1.2.826.0.1.3680043.2.1125.77.3");
    itk::EncapsulateMetaData<std::string>(d, "0020|0013", std::to_string(k + 1));
    itk::EncapsulateMetaData<std::string>(d, "0020|0032", ipp.str());
    itk::EncapsulateMetaData<std::string>(d, "0020|0037", orientation.str());
    itk::EncapsulateMetaData<std::string>(d, "0028|0030", spacing.str());
    itk::EncapsulateMetaData<std::string>(d, "0018|0050", std::to_string(image->GetSpacing()[2]));
    dictionary_pointers.push_back(&d);
    names.push_back((folder / ("img_" + series_uid.substr(series_uid.size() - 2) + "_" +
                               std::to_string((k * 7) % size[2] + 100) + ".dcm"))
                        .string());
  }
  auto writer = itk::ImageSeriesWriter<ShortImage, itk::Image<std::int16_t, 2>>::New();
  writer->SetInput(image);
  writer->SetImageIO(io);
  writer->SetFileNames(names);
  writer->SetMetaDataDictionaryArray(&dictionary_pointers);
  writer->Update();
}

// The read volume has the ITK image's voxels, each at the LPS position ITK gives it.
void expect_same_volume(const Volume& volume, ShortImage* image, double tolerance_mm) {
  const auto size = image->GetLargestPossibleRegion().GetSize();
  ASSERT_EQ(volume.geometry.size[0], size[0]);
  ASSERT_EQ(volume.geometry.size[1], size[1]);
  ASSERT_EQ(volume.geometry.size[2], size[2]);
  double worst_mm = 0.0;
  std::size_t n_different = 0;
  for (itk::IndexValueType k = 0; k < static_cast<itk::IndexValueType>(size[2]); ++k) {
    for (itk::IndexValueType j = 0; j < static_cast<itk::IndexValueType>(size[1]); ++j) {
      for (itk::IndexValueType i = 0; i < static_cast<itk::IndexValueType>(size[0]); ++i) {
        ShortImage::PointType expected;
        image->TransformIndexToPhysicalPoint({{i, j, k}}, expected);
        const auto got = volume.geometry.physical_from_index(
            {static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)});
        for (int a = 0; a < 3; ++a) worst_mm = std::max(worst_mm, std::abs(got[a] - expected[a]));
        const auto idx = volume.geometry.linear_idx(static_cast<std::size_t>(i), static_cast<std::size_t>(j),
                                                    static_cast<std::size_t>(k));
        n_different += volume.voxels[idx] != static_cast<float>(image->GetPixel({{i, j, k}})) ? 1 : 0;
      }
    }
  }
  EXPECT_LT(worst_mm, tolerance_mm);
  EXPECT_EQ(n_different, 0u) << "voxel values must survive the round trip exactly (integers)";
}

TEST(SegmentIo, SameVolumeInEveryFormatReadsBackToTheSamePhysicalCoordinates) {
  const fs::path folder = scratch("formats");
  ShortImage::Pointer image = test_image();
  write_with(folder / "ct.nii.gz", image.GetPointer(), itk::NiftiImageIO::New());
  write_with(folder / "ct.nrrd", image.GetPointer(), itk::NrrdImageIO::New());
  write_with(folder / "ct.mha", image.GetPointer(), itk::MetaImageIO::New());
  write_with(folder / "ct.mhd", image.GetPointer(), itk::MetaImageIO::New());  // header + ct.raw
  // NIfTI stores its transform as 32-bit floats: ~1e-5 relative at coordinates of ~50 mm. NRRD and
  // MetaImage write decimal text with enough digits for 1e-6 mm.
  expect_same_volume(read_volume(folder / "ct.nii.gz"), image.GetPointer(), 1e-3);
  expect_same_volume(read_volume(folder / "ct.nrrd"), image.GetPointer(), 1e-5);
  expect_same_volume(read_volume(folder / "ct.mha"), image.GetPointer(), 1e-5);
  expect_same_volume(read_volume(folder / "ct.mhd"), image.GetPointer(), 1e-5);
}

TEST(SegmentIo, DicomSeriesIsOrderedByPositionNotByFileName) {
  const fs::path folder = scratch("dicom");
  ShortImage::Pointer image = test_image();
  write_dicom_series(folder, image.GetPointer(), "1.2.826.0.1.3680043.2.1125.77.21");
  // DICOM decimal strings (DS) hold at most 16 characters: positions to ~1e-6 relative; the slice
  // spacing is derived from neighbouring positions. 1e-3 mm is far below any voxel size.
  expect_same_volume(read_volume(folder), image.GetPointer(), 1e-3);

  // A second series in the same folder makes the choice ambiguous: an Error, not a guess.
  write_dicom_series(folder, image.GetPointer(), "1.2.826.0.1.3680043.2.1125.77.22");
  try {
    read_volume(folder);
    FAIL() << "two series accepted";
  } catch (const Error& e) {
    EXPECT_NE(e.problem().find("2 DICOM series"), std::string::npos) << e.what();
  }
}

// A NIfTI-1 file written byte by byte (the standard's header layout), float32 voxels, with qform
// unset and an oblique sform in RAS mm: x_RAS = S · (i, j, k, 1).
void write_nifti_by_hand(const fs::path& file, const std::array<std::size_t, 3>& size,
                         const double sform[3][4], const std::array<double, 3>& spacing,
                         const std::vector<float>& voxels) {
  std::vector<char> header(352, 0);
  auto put_i32 = [&](std::size_t offset, std::int32_t v) { std::memcpy(&header[offset], &v, 4); };
  auto put_i16 = [&](std::size_t offset, std::int16_t v) { std::memcpy(&header[offset], &v, 2); };
  auto put_f32 = [&](std::size_t offset, double v) {
    const auto f = static_cast<float>(v);
    std::memcpy(&header[offset], &f, 4);
  };
  put_i32(0, 348);
  const std::int16_t dim[8] = {3,
                               static_cast<std::int16_t>(size[0]),
                               static_cast<std::int16_t>(size[1]),
                               static_cast<std::int16_t>(size[2]),
                               1,
                               1,
                               1,
                               1};
  for (int d = 0; d < 8; ++d) put_i16(40 + 2 * d, dim[d]);
  put_i16(70, 16);   // datatype FLOAT32
  put_i16(72, 32);   // bitpix
  put_f32(76, 1.0);  // qfac
  for (int a = 0; a < 3; ++a) put_f32(80 + 4 * a, spacing[a]);
  put_f32(108, 352.0);  // vox_offset
  put_f32(112, 1.0);    // scl_slope
  header[123] = 2;      // xyzt_units: mm
  put_i16(252, 0);      // qform_code: none
  put_i16(254, 1);      // sform_code: scanner anatomical
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) put_f32(280 + 16 * r + 4 * c, sform[r][c]);
  }
  std::memcpy(&header[344], "n+1\0", 4);
  std::ofstream out(file, std::ios::binary);
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  out.write(reinterpret_cast<const char*>(voxels.data()), static_cast<std::streamsize>(voxels.size() * 4));
}

TEST(SegmentIo, ObliqueNiftiPutsTheSphereWhereTheStandardSays) {
  const fs::path folder = scratch("nifti_ras");
  const std::array<std::size_t, 3> size{30, 26, 20};
  const std::array<double, 3> spacing{0.9, 1.1, 1.6};
  // Rotation about the RAS z axis by 0.4 rad and about x by −0.25 rad, times the spacing.
  const double a = -0.25, g = 0.4;
  const double rotation[3][3] = {{std::cos(g), -std::sin(g), 0.0},
                                 {std::cos(a) * std::sin(g), std::cos(a) * std::cos(g), -std::sin(a)},
                                 {std::sin(a) * std::sin(g), std::sin(a) * std::cos(g), std::cos(a)}};
  double sform[3][4];
  const double offset_ras[3] = {10.0, -60.0, 45.0};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) sform[r][c] = rotation[r][c] * spacing[c];
    sform[r][3] = offset_ras[r];
  }
  auto ras_of = [&](double i, double j, double k) {
    std::array<double, 3> x{};
    for (int r = 0; r < 3; ++r) x[r] = sform[r][0] * i + sform[r][1] * j + sform[r][2] * k + sform[r][3];
    return x;
  };
  // The sphere's centre is put at the RAS position of voxel (14, 12, 9.5), radius 6 mm.
  const std::array<double, 3> centre_ras = ras_of(14.0, 12.0, 9.5);
  const double radius_mm = 6.0;
  std::vector<float> voxels(size[0] * size[1] * size[2], 0.0f);
  std::size_t n_inside = 0;
  for (std::size_t k = 0; k < size[2]; ++k) {
    for (std::size_t j = 0; j < size[1]; ++j) {
      for (std::size_t i = 0; i < size[0]; ++i) {
        const auto x = ras_of(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
        const double d = std::hypot(x[0] - centre_ras[0], x[1] - centre_ras[1], x[2] - centre_ras[2]);
        if (d <= radius_mm) {
          voxels[i + size[0] * (j + size[1] * k)] = 1000.0f;
          ++n_inside;
        }
      }
    }
  }
  write_nifti_by_hand(folder / "oblique.nii", size, sform, spacing, voxels);

  const Volume volume = read_volume(folder / "oblique.nii");
  // LPS = (−R, −A, S).
  const std::array<double, 3> centre_lps{-centre_ras[0], -centre_ras[1], centre_ras[2]};
  std::size_t n_bright = 0;
  std::array<double, 3> centroid{0.0, 0.0, 0.0};
  double worst_excess_mm = 0.0;
  const ImageGeometry& geometry = volume.geometry;
  for (std::size_t k = 0; k < size[2]; ++k) {
    for (std::size_t j = 0; j < size[1]; ++j) {
      for (std::size_t i = 0; i < size[0]; ++i) {
        if (volume.voxels[geometry.linear_idx(i, j, k)] < 500.0f) continue;
        ++n_bright;
        const auto x = geometry.physical_from_index(
            {static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)});
        for (int c = 0; c < 3; ++c) centroid[c] += x[c];
        const double d = std::hypot(x[0] - centre_lps[0], x[1] - centre_lps[1], x[2] - centre_lps[2]);
        worst_excess_mm = std::max(worst_excess_mm, d - radius_mm);
      }
    }
  }
  ASSERT_EQ(n_bright, n_inside);
  // Every bright voxel's LPS centre lies in the sphere (1e-3 mm: float32 storage of the sform).
  EXPECT_LT(worst_excess_mm, 1e-3);
  // The bright voxels' centroid is the sphere's centre up to the voxelisation's asymmetry (0.3 mm,
  // a third of the smallest voxel).
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(centroid[c] / static_cast<double>(n_bright), centre_lps[c], 0.3);
}

void expect_error_containing(const std::function<void()>& action, const std::string& text) {
  try {
    action();
    ADD_FAILURE() << "no Error (expected one about '" << text << "')";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
}

TEST(SegmentIo, BadFilesGiveClearErrors) {
  const fs::path folder = scratch("errors");
  expect_error_containing([&] { read_volume(folder / "missing.nii.gz"); }, "no such file");
  std::ofstream(folder / "empty.nii.gz").close();
  expect_error_containing([&] { read_volume(folder / "empty.nii.gz"); }, "empty file");
  std::ofstream(folder / "text.nii") << "this is not an image\n";
  expect_error_containing([&] { read_volume(folder / "text.nii"); }, "not a readable file");
  std::ofstream(folder / "picture.png") << "png?";
  expect_error_containing([&] { read_volume(folder / "picture.png"); }, "unknown volume format");
  expect_error_containing([&] { read_volume(folder); }, "no DICOM series");

  // A gzip stream cut in half.
  ShortImage::Pointer image = test_image();
  write_with(folder / "whole.nii.gz", image.GetPointer(), itk::NiftiImageIO::New());
  {
    std::ifstream in(folder / "whole.nii.gz", std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(folder / "cut.nii.gz", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  }
  expect_error_containing([&] { read_volume(folder / "cut.nii.gz"); }, "truncated");
  // The same for an uncompressed NIfTI missing its last voxels.
  write_with(folder / "whole.nii", image.GetPointer(), itk::NiftiImageIO::New());
  fs::resize_file(folder / "whole.nii", fs::file_size(folder / "whole.nii") - 100);
  expect_error_containing([&] { read_volume(folder / "whole.nii"); }, "truncated");

  // A 2-D image and a vector image are not CT volumes.
  using Slice = itk::Image<std::int16_t, 2>;
  auto slice = Slice::New();
  Slice::SizeType slice_size;
  slice_size.Fill(8);
  slice->SetRegions(Slice::RegionType(slice_size));
  slice->Allocate(true);
  write_with(folder / "slice.nii", slice.GetPointer(), itk::NiftiImageIO::New());
  expect_error_containing([&] { read_volume(folder / "slice.nii"); }, "2-D image");
  using Field = itk::Image<itk::Vector<float, 3>, 3>;
  auto field = Field::New();
  Field::SizeType field_size;
  field_size.Fill(4);
  field->SetRegions(Field::RegionType(field_size));
  field->Allocate(true);
  write_with(folder / "field.mha", field.GetPointer(), itk::MetaImageIO::New());
  expect_error_containing([&] { read_volume(folder / "field.mha"); }, "3 components");

  // A CT-like float volume is not a label map.
  Volume ct;
  ct.geometry.size = {4, 4, 4};
  ct.voxels.assign(64, 1.5f);
  write_volume(folder / "float.nrrd", ct);
  expect_error_containing([&] { read_label_map(folder / "float.nrrd"); }, "not an integer label");
  fs::remove_all(folder);
}

// --- corrupt files that ITK reads without complaint ------------------------------------------------
// Each class of corruption below was read as a plausible volume before; now each is an Error that
// names the problem. The files are written by hand so that each carries exactly one fault.

// 4×3×2 float voxels, value = linear index.
constexpr std::size_t kSmallVoxels = 4 * 3 * 2;
std::string small_float_bytes(std::size_t n_voxels = kSmallVoxels) {
  std::vector<float> values(n_voxels);
  for (std::size_t idx = 0; idx < n_voxels; ++idx) values[idx] = static_cast<float>(idx);
  return std::string(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(float));
}

// A MetaImage of the small grid with `fields` (spacing, transform...) before the data.
void write_mha(const fs::path& file, const std::string& fields, const std::string& data) {
  std::ofstream(file, std::ios::binary) << "ObjectType = Image\nNDims = 3\nBinaryData = True\n"
                                           "BinaryDataByteOrderMSB = False\nDimSize = 4 3 2\n"
                                        << fields << "ElementType = MET_FLOAT\nElementDataFile = LOCAL\n"
                                        << data;
}

// A NRRD of the small grid in LPS with `fields` (space directions...) before the data.
void write_nrrd(const fs::path& file, const std::string& fields, const std::string& data) {
  std::ofstream(file, std::ios::binary)
      << "NRRD0004\ntype: float\ndimension: 3\nspace: left-posterior-superior\n"
         "sizes: 4 3 2\nendian: little\nencoding: raw\n"
      << fields << "\n"
      << data;
}

// A NIfTI-1 of the small grid (identity sform, 1 mm), then `edit` applied to its header bytes.
void write_small_nifti(const fs::path& file, const std::function<void(std::vector<char>&)>& edit = {},
                       std::size_t n_voxels_written = kSmallVoxels) {
  const double sform[3][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}};
  std::vector<float> voxels(n_voxels_written);
  for (std::size_t idx = 0; idx < n_voxels_written; ++idx) voxels[idx] = static_cast<float>(idx);
  write_nifti_by_hand(file, {4, 3, 2}, sform, {1.0, 1.0, 1.0}, voxels);
  if (!edit) return;
  std::ifstream in(file, std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  edit(bytes);
  std::ofstream(file, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

void put_f32_at(std::vector<char>& bytes, std::size_t offset, float value) {
  std::memcpy(&bytes[offset], &value, sizeof value);
}

void gzip_file(const fs::path& from, const fs::path& to) {
  std::ifstream in(from, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  gzFile out = gzopen(to.c_str(), "wb");
  ASSERT_NE(out, nullptr);
  gzwrite(out, bytes.data(), static_cast<unsigned>(bytes.size()));
  gzclose(out);
}

TEST(SegmentIoCorrupt, VoxelDataShorterThanTheHeaderSaysIsRefused) {
  const fs::path folder = scratch("short_data");
  // 10 of the 24 float voxels missing: 56 of 96 bytes, in every format and layout.
  const std::string expected = "truncated: expected 96 bytes of voxel data, ";
  const std::string short_data = small_float_bytes(kSmallVoxels - 10);
  write_mha(folder / "short.mha", "", short_data);
  expect_error_containing([&] { read_volume(folder / "short.mha"); }, expected + "the file holds 56");
  std::ofstream(folder / "short.mhd") << "ObjectType = Image\nNDims = 3\nDimSize = 4 3 2\n"
                                         "ElementType = MET_FLOAT\nElementDataFile = short.raw\n";
  std::ofstream(folder / "short.raw", std::ios::binary) << short_data;
  expect_error_containing([&] { read_volume(folder / "short.mhd"); }, expected + "short.raw holds 56");
  write_small_nifti(folder / "short.nii", {}, kSmallVoxels - 10);
  expect_error_containing([&] { read_volume(folder / "short.nii"); }, expected + "the file holds 56");
  // A whole gzip stream of a short NIfTI: the compression is intact, the content is not.
  gzip_file(folder / "short.nii", folder / "short.nii.gz");
  expect_error_containing([&] { read_volume(folder / "short.nii.gz"); },
                          expected + "the decompressed stream holds 56");
  // An Analyze-style pair: the header, and voxels in the .img beside it.
  write_small_nifti(folder / "pair.nii", [](std::vector<char>& bytes) {
    std::memcpy(&bytes[344], "ni1\0", 4);
    const float vox_offset = 0.0F;
    std::memcpy(&bytes[108], &vox_offset, 4);
  });
  {
    std::ifstream in(folder / "pair.nii", std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(folder / "pair.hdr", std::ios::binary) << bytes.substr(0, 348);
    std::ofstream(folder / "pair.img", std::ios::binary) << bytes.substr(352, 56);
  }
  expect_error_containing([&] { read_volume(folder / "pair.hdr"); }, expected + "pair.img holds 56");
  write_nrrd(folder / "short.nrrd", "", short_data);
  expect_error_containing([&] { read_volume(folder / "short.nrrd"); }, expected + "the file holds 56");
  // teem refuses short detached raw data itself; its reason is kept, on one line.
  std::ofstream(folder / "short.nhdr")
      << "NRRD0004\ntype: float\ndimension: 3\nsizes: 4 3 2\nendian: little\n"
         "encoding: raw\ndata file: short.raw\n\n";
  expect_error_containing([&] { read_volume(folder / "short.nhdr"); },
                          "fread got only 14 4-sized things, not 24");
}

// Issue 16: bytes inserted into a NIfTI (64 NUL bytes a third of the way in) shift every voxel after
// them, and ITK read the first 24 and dropped the rest. More data than the header's dimensions and
// datatype need is a header that does not describe its data: refused, .nii and .nii.gz alike (the
// float voxels are checked in the same pass that decompresses the stream).
TEST(SegmentIoCorrupt, VoxelDataLongerThanTheHeaderSaysIsRefused) {
  const fs::path folder = scratch("long_data");
  write_small_nifti(folder / "long.nii",
                    [](std::vector<char>& bytes) { bytes.insert(bytes.begin() + 360, 64, '\0'); });
  const std::string expected = "the header's dimensions and type need 96 bytes of voxel data, ";
  expect_error_containing([&] { read_volume(folder / "long.nii"); }, expected + "the file holds 160");
  gzip_file(folder / "long.nii", folder / "long.nii.gz");
  expect_error_containing([&] { read_volume(folder / "long.nii.gz"); },
                          expected + "the decompressed stream holds 160");
  // So is a NRRD or MetaImage whose raw voxels are followed by more (teem and MetaIO took the first).
  const std::string long_data = small_float_bytes() + std::string(64, '\0');
  write_nrrd(folder / "long.nrrd", "", long_data);
  expect_error_containing([&] { read_volume(folder / "long.nrrd"); }, "the file holds 160");
  write_mha(folder / "long.mha", "", long_data);
  expect_error_containing([&] { read_volume(folder / "long.mha"); }, "the file holds 160");
  // The same file without the inserted bytes reads, gzip or not.
  write_small_nifti(folder / "exact.nii");
  EXPECT_EQ(read_volume(folder / "exact.nii").voxels.size(), kSmallVoxels);
  gzip_file(folder / "exact.nii", folder / "exact.nii.gz");
  EXPECT_EQ(read_volume(folder / "exact.nii.gz").voxels.size(), kSmallVoxels);
}

TEST(SegmentIoCorrupt, NiftiWithABrokenMagicIsRefused) {
  const fs::path folder = scratch("magic");
  // NIfTI's reader takes a .nii without its "n+1" magic for an Analyze 7.5 file (no orientation).
  write_small_nifti(folder / "magic.nii",
                    [](std::vector<char>& header) { std::memcpy(&header[344], "x+1\0", 4); });
  expect_error_containing([&] { read_volume(folder / "magic.nii"); }, "magic 'x+1'");
  write_small_nifti(folder / "blank.nii", [](std::vector<char>& header) { std::memset(&header[344], 0, 4); });
  expect_error_containing([&] { read_volume(folder / "blank.nii"); }, "magic ''");
}

TEST(SegmentIoCorrupt, ZeroNegativeOrNanSpacingIsRefusedNamingTheAxis) {
  const fs::path folder = scratch("spacing");
  const std::string data = small_float_bytes();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  // pixdim[1..3] at bytes 80, 84, 88.
  write_small_nifti(folder / "zero.nii", [](std::vector<char>& header) { put_f32_at(header, 84, 0.0F); });
  expect_error_containing([&] { read_volume(folder / "zero.nii"); }, "pixdim[2] = 0");
  write_small_nifti(folder / "nan.nii", [&](std::vector<char>& header) { put_f32_at(header, 88, nan); });
  expect_error_containing([&] { read_volume(folder / "nan.nii"); }, "pixdim[3] = nan");
  write_small_nifti(folder / "negative.nii",
                    [](std::vector<char>& header) { put_f32_at(header, 80, -1.0F); });
  expect_error_containing([&] { read_volume(folder / "negative.nii"); }, "pixdim[1] = -1");
  write_mha(folder / "zero.mha", "ElementSpacing = 1 0 1\n", data);
  expect_error_containing([&] { read_volume(folder / "zero.mha"); }, "spacing along axis 1 (j) is 0");
  write_mha(folder / "nan.mha", "ElementSpacing = 1 1 nan\n", data);
  expect_error_containing([&] { read_volume(folder / "nan.mha"); }, "spacing along axis 2 (k) is nan");
  write_nrrd(folder / "zero.nrrd", "space directions: (0,0,0) (0,1,0) (0,0,1)\n", data);
  expect_error_containing([&] { read_volume(folder / "zero.nrrd"); }, "axis 0 (i)");
}

TEST(SegmentIoCorrupt, NonOrthonormalDirectionsAreRefusedStatingTheDeviation) {
  const fs::path folder = scratch("direction");
  const std::string data = small_float_bytes();
  // Axis j leans 0.5 towards axis i (a shear): ITK keeps it, and every voxel lands elsewhere.
  write_mha(folder / "shear.mha", "TransformMatrix = 1 0 0 0.5 1 0 0 0 1\n", data);
  expect_error_containing([&] { read_volume(folder / "shear.mha"); }, "not orthonormal");
  write_nrrd(folder / "shear.nrrd", "space directions: (1,0,0) (0.5,1,0) (0,0,1)\n", data);
  expect_error_containing([&] { read_volume(folder / "shear.nrrd"); }, "not orthonormal");
  // cos 63.43° = 0.447 between the normalised axes i and j: the deviation from the identity is stated.
  expect_error_containing([&] { read_volume(folder / "shear.nrrd"); }, "0.447");
}

TEST(SegmentIoCorrupt, NanOrInfiniteVoxelsAreRefusedWithTheirCount) {
  const fs::path folder = scratch("nan_voxels");
  std::vector<float> values(kSmallVoxels, 40.0F);
  values[3] = std::numeric_limits<float>::quiet_NaN();
  values[7] = std::numeric_limits<float>::quiet_NaN();
  values[11] = std::numeric_limits<float>::infinity();
  const std::string data(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(float));
  write_mha(folder / "nan.mha", "", data);
  expect_error_containing([&] { read_volume(folder / "nan.mha"); }, "3 voxels are NaN or infinite");
  expect_error_containing([&] { read_label_map(folder / "nan.mha"); }, "3 voxels are NaN or infinite");
  write_nrrd(folder / "nan.nrrd", "", data);
  expect_error_containing([&] { read_volume(folder / "nan.nrrd"); }, "first: voxel 3");
  // ITK's NIfTI reader replaces NaN voxels by numbers: they are found in the file's own bytes.
  const double identity[3][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}};
  write_nifti_by_hand(folder / "nan.nii", {4, 3, 2}, identity, {1, 1, 1}, values);
  expect_error_containing([&] { read_volume(folder / "nan.nii"); }, "3 voxels are NaN or infinite");
  expect_error_containing([&] { read_label_map(folder / "nan.nii"); }, "first: voxel 3");
}

// Issue 16 (found by scripts/bad_input_sweep.sh): a header ITK reads but cannot size, an unknown
// MetaImage ElementType, was exit 3 (ITK's exception escaped the header checks); now the header's
// fault, naming the file.
TEST(SegmentIoCorrupt, UnknownElementTypeIsAHeaderError) {
  const fs::path folder = scratch("element_type");
  std::ofstream(folder / "bogus.mha", std::ios::binary)
      << "ObjectType = Image\nNDims = 3\nBinaryData = True\nDimSize = 4 3 2\nElementType = MET_BOGUS\n"
         "ElementDataFile = LOCAL\n"
      << small_float_bytes();
  expect_error_containing([&] { read_volume(folder / "bogus.mha"); }, "bogus.mha: header: unreadable");
}

}  // namespace
}  // namespace hepaflow
