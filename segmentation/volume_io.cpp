#include "segmentation/volume_io.h"

#include <itkGDCMImageIO.h>
#include <itkGDCMSeriesFileNames.h>
#include <itkImageFileReader.h>
#include <itkImageFileWriter.h>
#include <itkImageSeriesReader.h>
#include <itkMetaImageIO.h>
#include <itkNiftiImageIO.h>
#include <itkNrrdImageIO.h>
#include <zlib.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <streambuf>
#include <string>

#include "pipeline/atomic_file.h"
#include "pipeline/error.h"
#include "pipeline/format.h"
#include "pipeline/progress.h"
#include "segmentation/itk_bridge.h"

namespace hepaflow {
namespace {

using Matrix3 = Eigen::Matrix3d;

Matrix3 world_from_index(const ImageGeometry& geometry) {
  Matrix3 direction;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) direction(r, c) = geometry.direction[3 * r + c];
  }
  return direction *
         Eigen::Vector3d(geometry.spacing_mm[0], geometry.spacing_mm[1], geometry.spacing_mm[2]).asDiagonal();
}

bool ends_with(const std::string& text, const std::string& suffix) {
  return text.size() >= suffix.size() &&
         text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string lower_case(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(), [](unsigned char c) { return std::tolower(c); });
  return text;
}

// The ImageIO for a file name, chosen by extension: deterministic, and independent of which ITK IO
// factories happen to be registered in the executable.
itk::ImageIOBase::Pointer image_io_for(const std::filesystem::path& file) {
  const std::string name = lower_case(file.filename().string());
  for (const char* extension : {".nii", ".nii.gz", ".hdr", ".img", ".img.gz"}) {
    if (ends_with(name, extension)) return itk::NiftiImageIO::New().GetPointer();
  }
  for (const char* extension : {".nrrd", ".nhdr"}) {
    if (ends_with(name, extension)) return itk::NrrdImageIO::New().GetPointer();
  }
  for (const char* extension : {".mha", ".mhd"}) {
    if (ends_with(name, extension)) return itk::MetaImageIO::New().GetPointer();
  }
  if (ends_with(name, ".dcm")) return itk::GDCMImageIO::New().GetPointer();
  throw Error(file, "",
              "unknown volume format (expected .nii, .nii.gz, .nrrd, .nhdr, .mha, .mhd, .dcm or a folder "
              "holding a DICOM series)");
}

// Checks what the file holds before reading its voxels, so that a wrong kind of file gets a message
// about what is wrong rather than ITK's exception text alone.
void check_image_information(const std::filesystem::path& file, itk::ImageIOBase* io) {
  const unsigned n_dimensions = io->GetNumberOfDimensions();
  if (n_dimensions < 3) {
    throw Error(file, "", "is a " + std::to_string(n_dimensions) + "-D image; a 3-D volume is needed");
  }
  for (unsigned d = 3; d < n_dimensions; ++d) {
    if (io->GetDimensions(d) > 1) {
      throw Error(file, "dimension " + std::to_string(d + 1),
                  "is a " + std::to_string(n_dimensions) + "-D image with " +
                      std::to_string(io->GetDimensions(d)) + " samples along dimension " +
                      std::to_string(d + 1) + "; a 3-D volume is needed");
    }
  }
  if (io->GetNumberOfComponents() != 1) {
    throw Error(file, "",
                "has " + std::to_string(io->GetNumberOfComponents()) +
                    " components per voxel; a scalar volume is needed");
  }
}

// --- the checks every volume passes ---------------------------------------------------------------
// ITK takes much that is wrong for a plausible volume: a zero spacing, a sheared direction matrix,
// NaN voxels. Every reader (single files, DICOM series) passes its result through validate_volume.

std::string axis_name(unsigned axis) {
  static const char* const kLetters[3] = {"i", "j", "k"};
  return "axis " + std::to_string(axis) + " (" + kLetters[axis] + ")";
}

void check_spacing(const std::filesystem::path& file, const std::string& item, unsigned axis,
                   double spacing_mm) {
  require(std::isfinite(spacing_mm) && spacing_mm > 0.0, file, item,
          "the voxel spacing along " + axis_name(axis) + " is " + format_number(spacing_mm) +
              ": it must be positive and finite");
}

// Columns of the direction matrix more than this from orthonormal (|DᵀD − I|) are refused: NIfTI's
// float32 and DICOM's 16-character decimal strings stay below 1e-5, while a sheared or scaled
// matrix moves every voxel (hepaflow's masks and distances assume an orthonormal grid).
constexpr double kMaxDirectionDeviation = 1e-3;

void check_direction(const std::filesystem::path& file, const ImageGeometry& geometry) {
  double worst = 0.0;
  unsigned worst_a = 0, worst_b = 0;
  for (unsigned a = 0; a < 3; ++a) {
    for (unsigned b = a; b < 3; ++b) {
      double dot = 0.0;
      for (unsigned r = 0; r < 3; ++r) dot += geometry.direction[3 * r + a] * geometry.direction[3 * r + b];
      const double deviation = std::abs(dot - (a == b ? 1.0 : 0.0));
      if (!(deviation <= worst)) {
        worst = deviation;
        worst_a = a;
        worst_b = b;
      }
    }
  }
  if (worst <= kMaxDirectionDeviation) return;
  const std::string where =
      worst_a == worst_b ? "the length of " + axis_name(worst_a) + " deviates by "
                         : "the cosine between " + axis_name(worst_a) + " and " + axis_name(worst_b) + " is ";
  throw Error(file, "direction",
              "the direction matrix is not orthonormal: " + where + format_number(worst, 3) + " (at most " +
                  format_number(kMaxDirectionDeviation) + " is accepted; a sheared grid is not supported)");
}

void check_geometry(const std::filesystem::path& file, const ImageGeometry& geometry) {
  require(geometry.n_voxels() > 0, file, "", "the volume has no voxels");
  for (unsigned a = 0; a < 3; ++a) check_spacing(file, "spacing", a, geometry.spacing_mm[a]);
  check_direction(file, geometry);
}

// NaN or infinite voxels would be taken as background by every threshold; an integer file cannot
// hold them, a float CT can (a failed reconstruction, a bad conversion).
template <class Pixel>
void check_voxels_finite(const std::filesystem::path& file, const ImageGeometry& geometry,
                         const Pixel* voxels) {
  std::size_t n_non_finite = 0;
  std::size_t first_idx = 0;
  for (std::size_t idx = 0; idx < geometry.n_voxels(); ++idx) {
    if (std::isfinite(static_cast<double>(voxels[idx]))) continue;
    if (n_non_finite++ == 0) first_idx = idx;
  }
  if (n_non_finite == 0) return;
  const std::size_t i = first_idx % geometry.size[0];
  const std::size_t j = first_idx / geometry.size[0] % geometry.size[1];
  const std::size_t k = first_idx / (geometry.size[0] * geometry.size[1]);
  throw Error(file, "voxel data",
              std::to_string(n_non_finite) + " voxel" + (n_non_finite == 1 ? " is" : "s are") +
                  " NaN or infinite (first: voxel " + std::to_string(first_idx) + " at index (" +
                  std::to_string(i) + ", " + std::to_string(j) + ", " + std::to_string(k) +
                  ")); every voxel needs a finite value");
}

template <class Pixel>
void validate_volume(const std::filesystem::path& file, const ImageGeometry& geometry, const Pixel* voxels) {
  check_geometry(file, geometry);
  check_voxels_finite(file, geometry, voxels);
}

ImageGeometry geometry_of(const itk::ImageIOBase& io) {
  ImageGeometry geometry;
  for (unsigned a = 0; a < 3; ++a) {
    geometry.size[a] = io.GetDimensions(a);
    geometry.spacing_mm[a] = io.GetSpacing(a);
    geometry.origin_mm[a] = io.GetOrigin(a);
    const std::vector<double> column = io.GetDirection(a);
    for (unsigned r = 0; r < 3; ++r) geometry.direction[3 * r + a] = column[r];
  }
  return geometry;
}

// --- what the format libraries read without complaint --------------------------------------------

// ITK's IO libraries report some faults on stderr themselves (MetaIO's "data not read completely",
// ITK's "is Analyze file and it's deprecated", GDCM's warnings) and carry on. The checks here say it
// in the one-line Error, so their chatter is discarded while a volume is read (hepaflow's own
// progress lines go through stdio, not std::cerr). `hepaflow run -j N` may read volumes on several
// threads at once: the first reader in silences, the last one out restores.
class QuietItk {
 public:
  QuietItk() {
    State& s = state();
    const std::lock_guard<std::mutex> lock(s.mutex);
    if (s.depth++ == 0) {
      s.previous_warnings = itk::Object::GetGlobalWarningDisplay();
      s.previous_cerr = std::cerr.rdbuf(&s.discard);
      itk::Object::GlobalWarningDisplayOff();
    }
  }
  ~QuietItk() {
    State& s = state();
    const std::lock_guard<std::mutex> lock(s.mutex);
    if (--s.depth == 0) {
      std::cerr.rdbuf(s.previous_cerr);
      itk::Object::SetGlobalWarningDisplay(s.previous_warnings);
    }
  }
  QuietItk(const QuietItk&) = delete;
  QuietItk& operator=(const QuietItk&) = delete;

 private:
  struct Discard : std::streambuf {
    int overflow(int c) override { return traits_type::not_eof(c); }
  };
  struct State {
    std::mutex mutex;
    int depth = 0;
    bool previous_warnings = true;
    std::streambuf* previous_cerr = nullptr;
    Discard discard;
  };
  static State& state() {
    static State shared;
    return shared;
  }
};

// The last line of an ITK exception: teem and MetaIO stack several lines, of which the last says
// what was wrong ("fread got only 14 4-sized things, not 24").
std::string itk_reason(const itk::ExceptionObject& e) {
  std::string text = e.GetDescription();
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) text.pop_back();
  const auto newline = text.rfind('\n');
  return newline == std::string::npos ? text : text.substr(newline + 1);
}

void require_voxel_bytes(const std::filesystem::path& file, std::uintmax_t n_expected, std::uintmax_t n_held,
                         const std::string& holder) {
  require(n_held >= n_expected, file, "voxel data",
          "truncated: expected " + std::to_string(n_expected) + " bytes of voxel data, " + holder +
              " holds " + std::to_string(n_held));
}

// ... and no more either: longer data is a header that does not describe it (the readers take the
// first voxels and drop the rest, so bytes inserted shift every voxel after them).
void require_exact_voxel_bytes(const std::filesystem::path& file, std::uintmax_t n_expected,
                               std::uintmax_t n_held, const std::string& holder) {
  require_voxel_bytes(file, n_expected, n_held, holder);
  require(n_held == n_expected, file, "voxel data",
          "the header's dimensions and type need " + std::to_string(n_expected) + " bytes of voxel data, " +
              holder + " holds " + std::to_string(n_held) +
              ": a header that does not describe its data (other dimensions, or bytes inserted)");
}

// Reads a file once, decompressed when it is gzip, handing `visit` each chunk and its offset; returns
// the bytes it holds. ITK's NIfTI reader accepts a gzip stream that ends early (a download cut short)
// and returns whatever it got, so the whole stream is read to check its length and CRC; a CT's voxels
// are checked in the same pass, since each decompression costs seconds. Chunks are a multiple of 8
// bytes from `aligned_from`, so that a visitor reading voxels from there never sees one split.
template <class Visit>
std::uintmax_t stream_content(const std::filesystem::path& file, std::uintmax_t aligned_from, Visit&& visit) {
  gzFile stream = gzopen(file.c_str(), "rb");
  require(stream != nullptr, file, "", "cannot open the file");
  std::vector<char> buffer(1 << 20);
  std::uintmax_t n_bytes = 0;
  int n_read = 0;
  while (true) {
    const std::uintmax_t to_aligned = n_bytes < aligned_from ? aligned_from - n_bytes : buffer.size();
    const auto wanted = static_cast<unsigned>(std::min<std::uintmax_t>(buffer.size(), to_aligned));
    n_read = gzread(stream, buffer.data(), wanted);
    if (n_read <= 0) break;
    visit(n_bytes, buffer.data(), static_cast<std::size_t>(n_read));
    n_bytes += static_cast<std::uintmax_t>(n_read);
  }
  // A stream cut short reads to its end like a whole one; zlib then reports Z_BUF_ERROR.
  int error_code = Z_OK;
  const std::string message = gzerror(stream, &error_code);
  const int close_code = gzclose_r(stream);
  require(n_read == 0 && error_code == Z_OK && close_code == Z_OK, file, "gzip stream",
          "truncated or corrupt compressed data" + (message.empty() ? std::string() : " (" + message + ")"));
  return n_bytes;
}

// The bytes a file holds, decompressed when it is gzip (its length and CRC checked).
std::uintmax_t content_bytes(const std::filesystem::path& file) {
  if (!ends_with(lower_case(file.filename().string()), ".gz")) return std::filesystem::file_size(file);
  return stream_content(file, 0, [](std::uintmax_t, const char*, std::size_t) {});
}

// NIfTI-1: the fields of the 348-byte header that ITK's reader passes over. A broken magic makes it
// read the file as Analyze 7.5 (no orientation); a zero or NaN pixdim becomes 1 mm.
struct NiftiFiles {
  std::filesystem::path header, data;
  bool single_file = true;  // .nii(.gz): header and voxels in one file, magic "n+1"; else "ni1"
};

std::optional<NiftiFiles> nifti_files(const std::filesystem::path& file) {
  const std::string name = lower_case(file.filename().string());
  if (ends_with(name, ".nii") || ends_with(name, ".nii.gz")) return NiftiFiles{file, file, true};
  const auto sibling = [&](const std::string& from,
                           const std::vector<std::string>& to) -> std::filesystem::path {
    const std::string stem = file.string().substr(0, file.string().size() - from.size());
    for (const std::string& extension : to) {
      if (std::filesystem::exists(stem + extension)) return stem + extension;
    }
    return {};
  };
  NiftiFiles files{file, file, false};
  if (ends_with(name, ".hdr")) files.data = sibling(".hdr", {".img", ".img.gz"});
  if (ends_with(name, ".img")) files.header = sibling(".img", {".hdr"});
  if (ends_with(name, ".img.gz")) files.header = sibling(".img.gz", {".hdr"});
  if (files.header.empty() || files.data.empty()) return std::nullopt;  // ITK names what is missing
  return files;
}

class NiftiHeader {
 public:
  // The header's bytes, or none when the file is too short or not NIfTI-1/Analyze (sizeof_hdr 348,
  // in either byte order; NIfTI-2 and others are left to ITK).
  static std::optional<NiftiHeader> read(const std::filesystem::path& file) {
    gzFile stream = gzopen(file.c_str(), "rb");
    if (stream == nullptr) return std::nullopt;
    NiftiHeader header;
    const int n_read = gzread(stream, header.bytes_.data(), static_cast<unsigned>(header.bytes_.size()));
    gzclose_r(stream);
    if (n_read != static_cast<int>(header.bytes_.size())) return std::nullopt;
    if (header.value<std::int32_t>(0) != 348) {
      header.swapped_ = true;
      if (header.value<std::int32_t>(0) != 348) return std::nullopt;
    }
    return header;
  }

  // The magic as text: its characters up to the first NUL, others as \xNN.
  std::string magic() const {
    std::string text;
    for (std::size_t offset = 344; offset < 347 && bytes_[offset] != '\0'; ++offset) {
      const auto c = static_cast<unsigned char>(bytes_[offset]);
      if (std::isprint(c)) {
        text += static_cast<char>(c);
      } else {
        char escaped[8];
        std::snprintf(escaped, sizeof escaped, "\\x%02x", c);
        text += escaped;
      }
    }
    return text;
  }
  bool magic_is(const char* expected) const { return std::memcmp(&bytes_[344], expected, 4) == 0; }
  bool magic_is_blank() const { return bytes_[344] == '\0' && bytes_[345] == '\0' && bytes_[346] == '\0'; }
  int n_dimensions() const { return value<std::int16_t>(40); }
  double pixdim(int d) const { return value<float>(76 + 4 * static_cast<std::size_t>(d)); }
  double vox_offset() const { return value<float>(108); }
  int datatype() const { return value<std::int16_t>(70); }
  bool swapped() const { return swapped_; }

 private:
  template <class T>
  T value(std::size_t offset) const {
    std::array<char, sizeof(T)> raw{};
    std::memcpy(raw.data(), &bytes_[offset], sizeof(T));
    if (swapped_) std::reverse(raw.begin(), raw.end());
    return std::bit_cast<T>(raw);
  }

  std::array<char, 348> bytes_{};
  bool swapped_ = false;
};

void check_nifti_header(const NiftiFiles& files, const NiftiHeader& header) {
  const std::filesystem::path& file = files.header;
  if (files.single_file) {
    require(header.magic_is("n+1"), file, "header",
            "magic '" + header.magic() +
                "' is not NIfTI-1's 'n+1': a damaged header (ITK would read the file as Analyze 7.5, "
                "without its orientation)");
  } else if (header.magic_is_blank()) {
    Progress::note(
        "warning: " + file.string() +
        ": an Analyze 7.5 header (no NIfTI magic): its orientation is not stored, ITK assumes one");
  } else {
    require(header.magic_is("ni1"), file, "header",
            "magic '" + header.magic() +
                "' is neither NIfTI-1's 'ni1' nor blank (Analyze 7.5): a damaged header");
  }
  const int n_axes = std::clamp(header.n_dimensions(), 0, 3);
  for (int d = 1; d <= n_axes; ++d) {
    const std::string name = "pixdim[" + std::to_string(d) + "]";
    require(std::isfinite(header.pixdim(d)) && header.pixdim(d) > 0.0, file, name,
            name + " = " + format_number(header.pixdim(d)) + ": the voxel spacing along " +
                axis_name(static_cast<unsigned>(d - 1)) +
                " must be positive and finite (ITK would take it for 1 mm)");
  }
}

// ITK's NIfTI reader turns NaN voxels of a float file into numbers, so validate_volume never sees
// them: the voxels are checked as stored (float32 or float64, either byte order).
class NonFiniteVoxels {
 public:
  NonFiniteVoxels(int datatype, bool swapped, std::uintmax_t offset, std::uintmax_t n_bytes)
      : datatype_(datatype), swapped_(swapped), offset_(offset), end_(offset + n_bytes) {}

  bool applies() const { return datatype_ == kFloat32 || datatype_ == kFloat64; }

  void operator()(std::uintmax_t at, const char* chunk, std::size_t n) {
    if (datatype_ == kFloat32) return scan<float>(at, chunk, n);
    if (datatype_ == kFloat64) scan<double>(at, chunk, n);
  }

  std::uintmax_t count() const { return n_non_finite_; }
  std::uintmax_t first() const { return first_; }

 private:
  static constexpr int kFloat32 = 16;
  static constexpr int kFloat64 = 64;

  template <class Float>
  void scan(std::uintmax_t at, const char* chunk, std::size_t n) {
    // Chunks start on voxel boundaries from the offset (stream_content's alignment).
    const std::uintmax_t begin = std::max(at, offset_);
    const std::uintmax_t end = std::min<std::uintmax_t>(at + n, end_);
    for (std::uintmax_t pos = begin; pos + sizeof(Float) <= end; pos += sizeof(Float)) {
      std::array<char, sizeof(Float)> raw{};
      std::memcpy(raw.data(), chunk + (pos - at), sizeof(Float));
      if (swapped_) std::reverse(raw.begin(), raw.end());
      if (std::isfinite(std::bit_cast<Float>(raw))) continue;
      if (n_non_finite_++ == 0) first_ = (pos - offset_) / sizeof(Float);
    }
  }

  int datatype_;
  bool swapped_;
  std::uintmax_t offset_, end_;
  std::uintmax_t n_non_finite_ = 0, first_ = 0;
};

// The voxel data must be as long as the header's dimensions and datatype make it: shorter is a file
// cut short (ITK pads it), longer a header that does not describe its data (other dimensions, or
// bytes inserted: ITK reads the first voxels and drops the rest).
void check_nifti_voxel_bytes(const NiftiFiles& files, const NiftiHeader& header, const itk::ImageIOBase& io) {
  const double vox_offset = files.single_file ? std::max(header.vox_offset(), 352.0) : header.vox_offset();
  if (!(vox_offset >= 0.0 && vox_offset < 1e15)) return;  // ITK refuses such an offset itself
  const auto offset = static_cast<std::uintmax_t>(vox_offset);
  const std::uintmax_t n_expected = io.GetImageSizeInBytes();
  NonFiniteVoxels non_finite(header.datatype(), header.swapped(), offset, n_expected);
  const bool compressed = ends_with(lower_case(files.data.string()), ".gz");
  const std::uintmax_t n_bytes = compressed || non_finite.applies()
                                     ? stream_content(files.data, offset,
                                                      [&](std::uintmax_t at, const char* chunk,
                                                          std::size_t n) { non_finite(at, chunk, n); })
                                     : std::filesystem::file_size(files.data);
  const std::string holder = files.data != files.header ? files.data.filename().string()
                             : compressed               ? "the decompressed stream"
                                                        : "the file";
  require_exact_voxel_bytes(files.header, n_expected, n_bytes > offset ? n_bytes - offset : 0, holder);
  if (non_finite.count() > 0) {
    throw Error(files.header, "voxel data",
                std::to_string(non_finite.count()) + " voxel" + (non_finite.count() == 1 ? " is" : "s are") +
                    " NaN or infinite (first: voxel " + std::to_string(non_finite.first()) +
                    "); every voxel needs a finite value (ITK's reader would replace them)");
  }
}

// MetaImage: a text header of "Key = value" lines ending with ElementDataFile. MetaIO cannot parse a
// NaN spacing (its error then names other fields) and reads a data file that ends early, padding it.
struct MetaImageHeader {
  std::map<std::string, std::string> fields;  // as written after '='
  std::uintmax_t data_offset = 0;             // first byte after the ElementDataFile line

  static MetaImageHeader read(const std::filesystem::path& file) {
    MetaImageHeader header;
    std::ifstream in(file, std::ios::binary);
    std::string line;
    while (std::getline(in, line)) {
      const auto equals = line.find('=');
      if (equals == std::string::npos) break;
      const auto trimmed = [](const std::string& text) {
        const auto first = text.find_first_not_of(" \t\r");
        const auto last = text.find_last_not_of(" \t\r");
        return first == std::string::npos ? std::string() : text.substr(first, last - first + 1);
      };
      const std::string key = trimmed(line.substr(0, equals));
      header.fields[key] = trimmed(line.substr(equals + 1));
      if (key == "ElementDataFile") {
        header.data_offset = static_cast<std::uintmax_t>(in.tellg());
        break;
      }
    }
    return header;
  }

  std::string field(const std::string& key) const {
    const auto it = fields.find(key);
    return it == fields.end() ? std::string() : it->second;
  }
};

void check_metaimage_spacing(const std::filesystem::path& file, const MetaImageHeader& header) {
  std::istringstream values(header.field("ElementSpacing"));
  std::string token;
  for (unsigned a = 0; a < 3 && values >> token; ++a) {
    char* end = nullptr;
    const double spacing_mm = std::strtod(token.c_str(), &end);
    if (*end == '\0') check_spacing(file, "ElementSpacing", a, spacing_mm);
  }
}

void check_metaimage_voxel_bytes(const std::filesystem::path& file, const MetaImageHeader& header,
                                 const itk::ImageIOBase& io) {
  // Compressed data (its length is checked by inflating) and slice lists are left to MetaIO.
  if (lower_case(header.field("CompressedData")) == "true") return;
  const std::string data_file = header.field("ElementDataFile");
  if (data_file.empty() || data_file == "LIST" || data_file.find_first_of("% ") != std::string::npos) return;
  const std::uintmax_t n_expected = io.GetImageSizeInBytes();
  if (data_file == "LOCAL") {
    const std::uintmax_t n_bytes = std::filesystem::file_size(file);
    require_exact_voxel_bytes(file, n_expected,
                              n_bytes > header.data_offset ? n_bytes - header.data_offset : 0, "the file");
    return;
  }
  const std::filesystem::path path = file.parent_path() / data_file;
  if (!std::filesystem::is_regular_file(path) || !header.field("HeaderSize").empty()) return;
  require_exact_voxel_bytes(file, n_expected, std::filesystem::file_size(path), path.filename().string());
}

// Checks of a file's own header that need no ITK (before it reads the header: MetaIO fails on a NaN
// spacing with a message about other fields).
void check_format_header(const std::filesystem::path& file, const std::string& format) {
  if (format == "NiftiImageIO") {
    const std::optional<NiftiFiles> files = nifti_files(file);
    if (!files) return;
    if (const std::optional<NiftiHeader> header = NiftiHeader::read(files->header)) {
      check_nifti_header(*files, *header);
    }
  } else if (format == "MetaImageIO") {
    check_metaimage_spacing(file, MetaImageHeader::read(file));
  }
}

// NRRD with its raw voxels attached (the common case of 3D Slicer's .nrrd without compression): they
// must be as long as the header says. teem refuses short data itself ("fread got only ..."), but reads
// the first voxels of longer data and drops the rest (bytes inserted shift every voxel after them).
// Compressed, detached and skipped data are left to teem.
void check_nrrd_voxel_bytes(const std::filesystem::path& file, const itk::ImageIOBase& io) {
  std::ifstream in(file, std::ios::binary);
  std::string line;
  std::map<std::string, std::string> fields;
  bool header_ended = false;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) {
      header_ended = true;
      break;
    }
    const auto colon = line.find(':');
    if (line.front() == '#' || colon == std::string::npos) continue;
    std::string key = lower_case(line.substr(0, colon));
    key.erase(std::remove(key.begin(), key.end(), ' '), key.end());
    const auto value_start = line.find_first_not_of(" =", colon + 1);
    fields[key] = value_start == std::string::npos ? std::string() : lower_case(line.substr(value_start));
  }
  if (!header_ended || fields["encoding"] != "raw" || fields.count("datafile") || fields.count("byteskip") ||
      fields.count("lineskip")) {
    return;
  }
  const auto data_offset = static_cast<std::uintmax_t>(in.tellg());
  const std::uintmax_t n_bytes = std::filesystem::file_size(file);
  const std::uintmax_t n_held = n_bytes > data_offset ? n_bytes - data_offset : 0;
  const std::uintmax_t n_expected = io.GetImageSizeInBytes();
  require_exact_voxel_bytes(file, n_expected, n_held, "the file");
}

// The voxel data must be as long as the header says (ITK pads a short file, or reads past it).
void check_voxel_data_length(const std::filesystem::path& file, const std::string& format,
                             const itk::ImageIOBase& io) {
  if (format == "NiftiImageIO") {
    const std::optional<NiftiFiles> files = nifti_files(file);
    const std::optional<NiftiHeader> header = files ? NiftiHeader::read(files->header) : std::nullopt;
    if (header) return check_nifti_voxel_bytes(*files, *header, io);
  } else if (format == "MetaImageIO") {
    return check_metaimage_voxel_bytes(file, MetaImageHeader::read(file), io);
  } else if (format == "NrrdImageIO" && ends_with(lower_case(file.filename().string()), ".nrrd")) {
    return check_nrrd_voxel_bytes(file, io);
  }
  if (ends_with(lower_case(file.filename().string()), ".gz")) content_bytes(file);
}

template <class Pixel>
typename itk_bridge::ItkImage<Pixel>::Pointer read_single_file(const std::filesystem::path& file) {
  if (std::filesystem::file_size(file) == 0) throw Error(file, "", "empty file");
  itk::ImageIOBase::Pointer io = image_io_for(file);
  const std::string format = io->GetNameOfClass();
  if (!io->CanReadFile(file.c_str())) {
    throw Error(file, "", "not a readable file of its format (" + format + "): corrupt or of another type");
  }
  check_format_header(file, format);
  // The checks ask ITK for sizes too, which throws on a header ITK read but cannot use (an unknown
  // MetaImage ElementType): that is the header's fault as well.
  try {
    io->SetFileName(file.c_str());
    io->ReadImageInformation();
    check_image_information(file, io);
    check_geometry(file, geometry_of(*io));
    check_voxel_data_length(file, format, *io);
  } catch (const itk::ExceptionObject& e) {
    throw Error(file, "header", "unreadable: " + itk_reason(e));
  }
  auto reader = itk::ImageFileReader<itk_bridge::ItkImage<Pixel>>::New();
  reader->SetImageIO(io);
  reader->SetFileName(file.string());
  try {
    reader->Update();
  } catch (const itk::ExceptionObject& e) {
    throw Error(file, "voxel data", "unreadable (truncated or corrupt?): " + itk_reason(e));
  }
  return reader->GetOutput();
}

template <class Pixel>
typename itk_bridge::ItkImage<Pixel>::Pointer read_dicom_series(const std::filesystem::path& folder) {
  auto names = itk::GDCMSeriesFileNames::New();
  names->SetGlobalWarningDisplay(false);
  std::vector<std::string> uids;
  try {
    names->SetDirectory(folder.string());
    uids = names->GetSeriesUIDs();
  } catch (const itk::ExceptionObject& e) {
    throw Error(folder, "", "cannot scan the folder for DICOM files: " + itk_reason(e));
  }
  if (uids.empty()) throw Error(folder, "", "no DICOM series in this folder");
  if (uids.size() > 1) {
    throw Error(folder, "",
                "holds " + std::to_string(uids.size()) +
                    " DICOM series; put the series to segment in a folder of its own (first two: " + uids[0] +
                    ", " + uids[1] + ")");
  }
  // GDCMSeriesFileNames orders the slices by their position along the slice normal (gdcm's
  // IPPSorter), which is what fixes the volume's geometry; file names carry no meaning.
  const std::vector<std::string> files = names->GetFileNames(uids.front());
  auto io = itk::GDCMImageIO::New();
  auto reader = itk::ImageSeriesReader<itk_bridge::ItkImage<Pixel>>::New();
  reader->SetImageIO(io);
  reader->SetFileNames(files);
  try {
    reader->Update();
  } catch (const itk::ExceptionObject& e) {
    throw Error(folder, "series " + uids.front(), "unreadable: " + itk_reason(e));
  }
  if (io->GetNumberOfComponents() != 1) {
    throw Error(folder, "series " + uids.front(),
                "has " + std::to_string(io->GetNumberOfComponents()) +
                    " components per voxel; a scalar volume is needed");
  }
  return reader->GetOutput();
}

template <class Pixel>
typename itk_bridge::ItkImage<Pixel>::Pointer read_itk(const std::filesystem::path& file) {
  if (!std::filesystem::exists(file)) throw Error(file, "", "no such file or folder");
  const QuietItk quiet;
  typename itk_bridge::ItkImage<Pixel>::Pointer image =
      std::filesystem::is_directory(file) ? read_dicom_series<Pixel>(file) : read_single_file<Pixel>(file);
  validate_volume(file, itk_bridge::geometry_of(image), image->GetBufferPointer());
  return image;
}

template <class Pixel>
void write_itk(const std::filesystem::path& file, const Image<Pixel>& image) {
  require(image.voxels.size() == image.geometry.n_voxels(), file, "",
          "internal: voxel count does not match the grid");
  auto itk_image = itk_bridge::wrap(image);
  write_atomically(file, [&](const std::filesystem::path& temporary) {
    auto writer = itk::ImageFileWriter<itk_bridge::ItkImage<Pixel>>::New();
    writer->SetImageIO(image_io_for(file));
    writer->SetFileName(temporary.string());
    writer->SetInput(itk_image);
    writer->SetUseCompression(true);
    try {
      writer->Update();
    } catch (const itk::ExceptionObject& e) {
      throw Error(file, "", std::string("ITK could not write the volume: ") + e.GetDescription());
    }
  });
}

}  // namespace

std::array<double, 3> ImageGeometry::physical_from_index(const std::array<double, 3>& index) const {
  const Eigen::Vector3d x = Eigen::Vector3d(origin_mm[0], origin_mm[1], origin_mm[2]) +
                            world_from_index(*this) * Eigen::Vector3d(index[0], index[1], index[2]);
  return {x[0], x[1], x[2]};
}

std::array<double, 3> ImageGeometry::index_from_physical(const std::array<double, 3>& point_mm) const {
  const Eigen::Vector3d index =
      world_from_index(*this).inverse() * (Eigen::Vector3d(point_mm[0], point_mm[1], point_mm[2]) -
                                           Eigen::Vector3d(origin_mm[0], origin_mm[1], origin_mm[2]));
  return {index[0], index[1], index[2]};
}

bool ImageGeometry::nearest_voxel(const std::array<double, 3>& point_mm,
                                  std::array<std::size_t, 3>& voxel) const {
  const std::array<double, 3> index = index_from_physical(point_mm);
  for (int a = 0; a < 3; ++a) {
    const double rounded = std::round(index[a]);
    if (!(rounded >= 0.0) || rounded > static_cast<double>(size[a]) - 1.0) return false;
    voxel[a] = static_cast<std::size_t>(rounded);
  }
  return true;
}

double ImageGeometry::voxel_volume_mm3() const { return std::abs(world_from_index(*this).determinant()); }

bool same_grid(const ImageGeometry& a, const ImageGeometry& b, double tolerance_mm) {
  if (a.size != b.size) return false;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(a.spacing_mm[i] - b.spacing_mm[i]) > tolerance_mm) return false;
    if (std::abs(a.origin_mm[i] - b.origin_mm[i]) > tolerance_mm) return false;
  }
  for (int i = 0; i < 9; ++i) {
    if (std::abs(a.direction[i] - b.direction[i]) > 1e-6) return false;
  }
  return true;
}

Volume read_volume(const std::filesystem::path& file) {
  auto image = read_itk<float>(file);
  return itk_bridge::copy_from<float>(image.GetPointer());
}

LabelMap read_label_map(const std::filesystem::path& file) {
  // Read as double so that a float-valued image is recognised as not being a label map.
  auto image = read_itk<double>(file);
  const double* voxels = image->GetBufferPointer();
  const std::size_t n_voxels = image->GetLargestPossibleRegion().GetNumberOfPixels();
  for (std::size_t idx = 0; idx < n_voxels; ++idx) {
    const double value = voxels[idx];
    if (value != std::round(value) || std::abs(value) > std::numeric_limits<std::int32_t>::max()) {
      throw Error(file, "voxel " + std::to_string(idx),
                  "value " + std::to_string(value) + " is not an integer label: not a label map");
    }
  }
  return itk_bridge::copy_from<std::int32_t>(image.GetPointer());
}

void write_mask(const std::filesystem::path& file, const Mask& mask) { write_itk(file, mask); }

void write_volume(const std::filesystem::path& file, const Volume& volume) { write_itk(file, volume); }

std::optional<VoxelBox> nonzero_box(const Mask& mask) {
  const ImageGeometry& g = mask.geometry;
  VoxelBox box{{g.size[0], g.size[1], g.size[2]}, {0, 0, 0}};
  bool any = false;
  const auto nonzero = [](std::uint8_t value) { return value != 0; };
  for (std::size_t k = 0; k < g.size[2]; ++k) {
    for (std::size_t j = 0; j < g.size[1]; ++j) {
      // A row's first and last non-zero voxels bound it: most rows of a vessel mask are empty.
      const std::uint8_t* row = mask.voxels.data() + g.linear_idx(0, j, k);
      const std::uint8_t* end = row + g.size[0];
      const std::uint8_t* first = std::find_if(row, end, nonzero);
      if (first == end) continue;
      const std::uint8_t* last = end - 1;
      while (*last == 0) --last;
      any = true;
      box.lo[0] = std::min(box.lo[0], static_cast<std::size_t>(first - row));
      box.hi[0] = std::max(box.hi[0], static_cast<std::size_t>(last - row));
      box.lo[1] = std::min(box.lo[1], j);
      box.hi[1] = std::max(box.hi[1], j);
      box.lo[2] = std::min(box.lo[2], k);
      box.hi[2] = std::max(box.hi[2], k);
    }
  }
  if (!any) return std::nullopt;
  return box;
}

}  // namespace hepaflow
