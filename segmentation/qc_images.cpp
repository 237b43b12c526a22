#include "segmentation/qc_images.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "pipeline/atomic_file.h"
#include "pipeline/error.h"

namespace hepaflow {
namespace {

// One display plane: the LPS axis it is normal to, and the LPS axes (with their sign) that run to the
// right along columns and downwards along rows.
struct View {
  const char* name;
  int normal_axis;
  int column_axis;
  int column_sign;
  int row_axis;
  int row_sign;
};

// Radiological display: axial seen from the feet (L right, P down), coronal from the front (L right,
// S up), sagittal from the patient's left (A left... P right, S up).
constexpr View kViews[] = {
    {"axial", 2, 0, +1, 1, +1}, {"coronal", 1, 0, +1, 2, -1}, {"sagittal", 0, 1, +1, 2, -1}};

// BGR colours of the overlays, in order.
const cv::Scalar kColours[] = {{60, 60, 255},  {255, 140, 40}, {60, 220, 60},  {0, 220, 255},
                               {255, 60, 255}, {255, 255, 60}, {40, 130, 255}, {180, 120, 255}};

// For each LPS axis, the image axis closest to it and whether they point the same way. Oblique
// volumes are shown on their nearest image planes (the pictures are for checking, not measuring).
void image_axes(const ImageGeometry& g, std::array<int, 3>& axis_of, std::array<int, 3>& sign_of) {
  std::array<bool, 3> taken{false, false, false};
  for (int world = 0; world < 3; ++world) {
    int best = -1;
    for (int c = 0; c < 3; ++c) {
      if (taken[c]) continue;
      if (best < 0 || std::abs(g.direction[3 * world + c]) > std::abs(g.direction[3 * world + best]))
        best = c;
    }
    taken[best] = true;
    axis_of[world] = best;
    sign_of[world] = g.direction[3 * world + best] >= 0.0 ? 1 : -1;
  }
}

cv::Mat render(const Volume& volume, const std::vector<QcOverlay>& overlays, const View& view,
               const std::array<double, 3>& through_index, double window_lo, double window_hi) {
  const ImageGeometry& g = volume.geometry;
  std::array<int, 3> axis_of{};
  std::array<int, 3> sign_of{};
  image_axes(g, axis_of, sign_of);
  const int slice_axis = axis_of[view.normal_axis];
  const int col_axis = axis_of[view.column_axis];
  const int row_axis = axis_of[view.row_axis];
  const bool flip_cols = sign_of[view.column_axis] * view.column_sign < 0;
  const bool flip_rows = sign_of[view.row_axis] * view.row_sign < 0;
  const auto n_cols = static_cast<int>(g.size[col_axis]);
  const auto n_rows = static_cast<int>(g.size[row_axis]);
  const auto slice = static_cast<std::size_t>(
      std::clamp(std::lround(through_index[slice_axis]), 0L, static_cast<long>(g.size[slice_axis]) - 1));

  cv::Mat picture(n_rows, n_cols, CV_8UC3);
  const double scale = 255.0 / std::max(window_hi - window_lo, 1e-9);
  for (int r = 0; r < n_rows; ++r) {
    for (int c = 0; c < n_cols; ++c) {
      std::array<std::size_t, 3> v{};
      v[slice_axis] = slice;
      v[col_axis] = static_cast<std::size_t>(flip_cols ? n_cols - 1 - c : c);
      v[row_axis] = static_cast<std::size_t>(flip_rows ? n_rows - 1 - r : r);
      const std::size_t idx = g.linear_idx(v[0], v[1], v[2]);
      const double grey = std::clamp((volume.voxels[idx] - window_lo) * scale, 0.0, 255.0);
      cv::Vec3d colour(grey, grey, grey);
      for (std::size_t o = 0; o < overlays.size(); ++o) {
        if (overlays[o].mask->voxels[idx] == 0) continue;
        const cv::Scalar& tint = kColours[o % std::size(kColours)];
        for (int ch = 0; ch < 3; ++ch) colour[ch] = 0.45 * colour[ch] + 0.55 * tint[ch];
      }
      picture.at<cv::Vec3b>(r, c) = cv::Vec3b(static_cast<uchar>(colour[0]), static_cast<uchar>(colour[1]),
                                              static_cast<uchar>(colour[2]));
    }
  }
  // Square pixels in mm, about 512 pixels along the longer side.
  const double width_mm = n_cols * g.spacing_mm[col_axis];
  const double height_mm = n_rows * g.spacing_mm[row_axis];
  const double mm_per_pixel = std::max(width_mm, height_mm) / 512.0;
  const int width = std::max(1, static_cast<int>(std::lround(width_mm / mm_per_pixel)));
  const int height = std::max(1, static_cast<int>(std::lround(height_mm / mm_per_pixel)));
  cv::Mat shown;
  cv::resize(picture, shown, cv::Size(width, height), 0, 0, cv::INTER_NEAREST);

  // A cross where the slices meet.
  const double col = flip_cols ? n_cols - 1 - through_index[col_axis] : through_index[col_axis];
  const double row = flip_rows ? n_rows - 1 - through_index[row_axis] : through_index[row_axis];
  const cv::Point centre(static_cast<int>((col + 0.5) * width / n_cols),
                         static_cast<int>((row + 0.5) * height / n_rows));
  cv::drawMarker(shown, centre, cv::Scalar(0, 255, 255), cv::MARKER_CROSS, 15, 1);

  // The legend below the picture: one coloured box and name per structure.
  const int line_px = 18;
  cv::Mat legend(line_px * static_cast<int>(overlays.size() + 1) + 6, width, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::putText(legend, std::string(view.name) + " slice " + std::to_string(slice), cv::Point(4, line_px - 4),
              cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  for (std::size_t o = 0; o < overlays.size(); ++o) {
    const int y = line_px * static_cast<int>(o + 1);
    cv::rectangle(legend, cv::Rect(4, y + 3, 12, 12), kColours[o % std::size(kColours)], cv::FILLED);
    cv::putText(legend, overlays[o].name, cv::Point(22, y + 14), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
  cv::Mat out;
  cv::vconcat(shown, legend, out);
  return out;
}

}  // namespace

std::array<double, 3> volume_centre_mm(const ImageGeometry& geometry) {
  return geometry.physical_from_index({(static_cast<double>(geometry.size[0]) - 1.0) / 2.0,
                                       (static_cast<double>(geometry.size[1]) - 1.0) / 2.0,
                                       (static_cast<double>(geometry.size[2]) - 1.0) / 2.0});
}

std::vector<std::filesystem::path> write_qc_images(const std::filesystem::path& folder,
                                                   const std::string& prefix, const Volume& volume,
                                                   const std::vector<QcOverlay>& overlays,
                                                   const std::array<double, 3>& through_mm, double window_lo,
                                                   double window_hi) {
  for (const QcOverlay& overlay : overlays) {
    require(overlay.mask != nullptr && same_grid(overlay.mask->geometry, volume.geometry), folder,
            "overlay " + overlay.name, "internal: the mask is not on the volume's grid");
  }
  const std::array<double, 3> through_index = volume.geometry.index_from_physical(through_mm);
  std::vector<std::filesystem::path> written;
  for (const View& view : kViews) {
    const cv::Mat picture = render(volume, overlays, view, through_index, window_lo, window_hi);
    const std::filesystem::path file = folder / (prefix + view.name + ".png");
    write_atomically(file, [&](const std::filesystem::path& temporary) {
      if (!cv::imwrite(temporary.string(), picture)) throw Error(file, "", "OpenCV could not write the PNG");
    });
    written.push_back(file);
  }
  return written;
}

std::array<double, 3> qc_crossing_mm(const std::vector<QcOverlay>& overlays, const ImageGeometry& geometry) {
  const Mask* smallest = nullptr;
  std::size_t smallest_count = 0;
  for (const QcOverlay& overlay : overlays) {
    const Mask& mask = *overlay.mask;
    const auto count = static_cast<std::size_t>(
        std::count_if(mask.voxels.begin(), mask.voxels.end(), [](std::uint8_t v) { return v != 0; }));
    if (count > 0 && (smallest == nullptr || count < smallest_count)) {
      smallest = &mask;
      smallest_count = count;
    }
  }
  if (smallest == nullptr) return volume_centre_mm(geometry);
  const ImageGeometry& g = smallest->geometry;
  std::array<std::vector<std::size_t>, 3> per_slice{std::vector<std::size_t>(g.size[0]),
                                                    std::vector<std::size_t>(g.size[1]),
                                                    std::vector<std::size_t>(g.size[2])};
  for (std::size_t k = 0; k < g.size[2]; ++k) {
    for (std::size_t j = 0; j < g.size[1]; ++j) {
      for (std::size_t i = 0; i < g.size[0]; ++i) {
        if (smallest->voxels[g.linear_idx(i, j, k)] == 0) continue;
        ++per_slice[0][i];
        ++per_slice[1][j];
        ++per_slice[2][k];
      }
    }
  }
  std::array<double, 3> median_idx{};
  for (int a = 0; a < 3; ++a) {
    std::size_t below = 0;
    std::size_t idx = 0;
    while (2 * (below + per_slice[a][idx]) < smallest_count) below += per_slice[a][idx++];
    median_idx[a] = static_cast<double>(idx);
  }
  return g.physical_from_index(median_idx);
}

}  // namespace hepaflow
