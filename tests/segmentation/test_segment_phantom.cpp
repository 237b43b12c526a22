// The segment stage on the hepaflow phantom (phantom/): with the windows and seeds of its
// truth/seeds.toml, the portal vein, hepatic artery and liver masks match the phantom's truth masks
// (Dice), every surface is a closed 2-manifold, and the vessel surfaces lie close to the truth tubes
// (the networks' centerlines and radii). Each phantom is segmented twice: with the paper's rule (the
// window's lower bound is the boundary) and with the half-maximum boundary for the two vessel trees
// (`--half-maximum portal_vein --half-maximum hepatic_artery`, segmentation/half_maximum.h), the
// option a user sets for thin vessels; the liver keeps its window in both.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "graph/network.h"
#include "phantom/phantom.h"
#include "pipeline/options.h"
#include "pipeline/progress.h"
#include "segmentation/segment.h"
#include "segmentation/volume_io.h"

namespace hepaflow {
namespace {

namespace fs = std::filesystem;

std::array<double, 3> seed_of(const toml::table& seeds, const std::string& name, const fs::path& file) {
  const auto values = options_detail::toml_to<std::vector<double>>(seeds.at(name), file, "seeds." + name, {});
  EXPECT_EQ(values.size(), 3u);
  return {values.at(0), values.at(1), values.at(2)};
}

std::pair<double, double> window_of(const toml::table& windows, const std::string& name,
                                    const fs::path& file) {
  const auto values =
      options_detail::toml_to<std::vector<double>>(windows.at(name), file, "windows_hu." + name, {});
  EXPECT_EQ(values.size(), 2u);
  return {values.at(0), values.at(1)};
}

struct Overlap {
  std::size_t n_mask = 0, n_truth = 0, n_both = 0;
  double dice() const { return 2.0 * static_cast<double>(n_both) / static_cast<double>(n_mask + n_truth); }
};

Overlap overlap(const LabelMap& mask, const LabelMap& truth) {
  Overlap o;
  for (std::size_t idx = 0; idx < mask.voxels.size(); ++idx) {
    const bool in_mask = mask.voxels[idx] != 0;
    const bool in_truth = truth.voxels[idx] != 0;
    o.n_mask += in_mask;
    o.n_truth += in_truth;
    o.n_both += in_mask && in_truth;
  }
  return o;
}

// Signed distance (mm, negative inside) from `x` to the union of the network's tubes, drawn as the
// phantom draws them (phantom/rasterizer.h): per pair of consecutive centerline points, the radius
// interpolated at the closest point of the segment.
double tube_distance_mm(const Network& network, const std::array<double, 3>& x) {
  double best = 1e300;
  for (const Vessel& vessel : network.vessels) {
    for (std::size_t p = 0; p + 1 < vessel.points.size(); ++p) {
      const CenterlinePoint& a = vessel.points[p];
      const CenterlinePoint& b = vessel.points[p + 1];
      double ab2 = 0.0, ax_ab = 0.0;
      for (int c = 0; c < 3; ++c) {
        ab2 += (b.position[c] - a.position[c]) * (b.position[c] - a.position[c]);
        ax_ab += (x[c] - a.position[c]) * (b.position[c] - a.position[c]);
      }
      const double t = ab2 > 0.0 ? std::clamp(ax_ab / ab2, 0.0, 1.0) : 0.0;
      double d2 = 0.0;
      for (int c = 0; c < 3; ++c) {
        const double q = a.position[c] + t * (b.position[c] - a.position[c]);
        d2 += (x[c] - q) * (x[c] - q);
      }
      best = std::min(best, std::sqrt(d2) - (a.radius + t * (b.radius - a.radius)));
    }
  }
  return best;
}

struct CaseResult {
  std::map<std::string, double> dice;                // structure -> Dice against the truth mask
  std::map<std::string, double> mean_distance_mm;    // vessel -> mean |surface-to-truth distance|
  std::map<std::string, double> distance_p95_mm;     // ... and its 95th percentile
  std::map<std::string, long> euler_characteristic;  // structure -> of its surface
};

// Segments the phantom in `folder` into `folder/<label>` and measures the result.
CaseResult segment_and_measure(const fs::path& folder, bool half_maximum, const std::string& label) {
  const fs::path seeds_file = folder / "phantom" / "truth" / "seeds.toml";
  const toml::value root = parse_toml_file(seeds_file);
  const toml::table& seeds = toml_section(root.as_table(), "seeds", seeds_file);
  const toml::table& windows = toml_section(root.as_table(), "windows_hu", seeds_file);

  SegmentOptions options;
  options.input = {folder / "phantom" / "ct.nii.gz"};
  options.output = folder / (half_maximum ? "half_maximum" : "window");
  options.tissue = "liver";
  options.qc = !half_maximum;
  for (const std::string name : {"portal_vein", "hepatic_artery", "liver"}) {
    StructureSpec s;
    s.name = name;
    std::tie(s.lower, s.upper) = window_of(windows, name == "liver" ? "liver" : "vessels", seeds_file);
    s.seeds_mm = {seed_of(seeds, name, seeds_file)};
    s.half_maximum = half_maximum && name != "liver";
    options.structures.push_back(s);
  }
  CaseResult result;
  const SegmentReport report = run_segment(options);
  for (const StructureReport& s : report.structures) {
    result.euler_characteristic[s.name] = s.euler_characteristic;
    std::printf("measured: %s %s surface Euler characteristic %ld\n", label.c_str(), s.name.c_str(),
                s.euler_characteristic);
  }
  for (const std::string name : {"portal_vein", "hepatic_artery", "liver"}) {
    const LabelMap mask = read_label_map(options.output / (name + ".mask.nii.gz"));
    const LabelMap truth = read_label_map(folder / "phantom" / "truth" / (name + ".mask.nii.gz"));
    EXPECT_TRUE(same_grid(mask.geometry, truth.geometry, 1e-3)) << name;
    const Overlap o = overlap(mask, truth);
    result.dice[name] = o.dice();
    std::printf("measured: %s %s Dice %.4f (%zu voxels in the mask, %zu in the truth, %zu in both)\n",
                label.c_str(), name.c_str(), o.dice(), o.n_mask, o.n_truth, o.n_both);
  }
  for (const std::string name : {"portal_vein", "hepatic_artery"}) {
    const Network truth = read_network(folder / "phantom" / "truth" / (name + ".network.json"));
    Mask mask;
    const LabelMap labels = read_label_map(options.output / (name + ".mask.nii.gz"));
    mask.geometry = labels.geometry;
    mask.voxels.assign(labels.voxels.begin(), labels.voxels.end());
    const TriangleMesh surface = extract_surface(mask, options.surface, name);
    std::vector<double> distances;
    distances.reserve(surface.vertices_mm.size());
    for (const auto& v : surface.vertices_mm) distances.push_back(std::abs(tube_distance_mm(truth, v)));
    double sum = 0.0;
    for (const double d : distances) sum += d;
    const auto p95 =
        distances.begin() + static_cast<std::ptrdiff_t>(0.95 * static_cast<double>(distances.size()));
    std::nth_element(distances.begin(), p95, distances.end());
    result.mean_distance_mm[name] = sum / static_cast<double>(distances.size());
    result.distance_p95_mm[name] = *p95;
    std::printf("measured: %s %s surface-to-truth |distance| mean %.3f mm, 95th percentile %.3f mm\n",
                label.c_str(), name.c_str(), result.mean_distance_mm[name], result.distance_p95_mm[name]);
  }
  return result;
}

void segment_phantom(double size, bool oblique) {
  Progress::set_quiet(true);
  const std::string label =
      "phantom size " + std::to_string(size).substr(0, 3) + (oblique ? " (oblique)" : "");
  const fs::path folder =
      fs::temp_directory_path() / ("hepaflow_test_segment_phantom_" + std::to_string(::getpid()) + "_" +
                                   std::to_string(size).substr(0, 3) + (oblique ? "_oblique" : ""));
  fs::remove_all(folder);
  PhantomOptions phantom;
  phantom.size = size;
  phantom.voxel_size_mm = {0.8};  // the phantom's default
  phantom.oblique = oblique;
  make_phantom(phantom, folder / "phantom");
  const double voxel_mm = phantom.voxel_size_mm.front();

  for (const bool half_maximum : {false, true}) {
    const std::string mode = label + (half_maximum ? ", half maximum" : ", window");
    const CaseResult r = segment_and_measure(folder, half_maximum, mode);
    for (const auto& [name, chi] : r.euler_characteristic) {
      // run_segment refuses surfaces that are not closed 2-manifolds. A closed orientable surface has
      // Euler characteristic 2 − 2g (g handles): even and at most 2. It is not always 2, since
      // voxelised branches that pass within a voxel of each other may fuse into a loop.
      EXPECT_LE(chi, 2) << mode << " " << name;
      EXPECT_EQ(chi % 2, 0) << mode << " " << name;
    }
    for (const auto& [name, d] : r.dice) {
      // Dice >= 0.9 (issue 4). The phantom draws partial volume, a 0.5 mm PSF and 10 HU noise, so only
      // boundary voxels can differ; on vessels 2–5 voxels across these are a large share.
      // The paper's rule misses it for the hepatic artery at size 0.6 (measured 0.888): the phantom's
      // vessel window (150 HU) is the portal vein's half level (liver 100, portal 200 HU) but a third
      // of the artery's contrast (250 HU), so the artery comes out ~25% too large (901 voxels against
      // 725; 0.92 at size 1, where the arteries are wider). That is what the half-maximum boundary
      // corrects, and with it every mask must reach 0.9; the window keeps 0.85 as a regression bound.
      const bool window_artery = !half_maximum && name == "hepatic_artery";
      EXPECT_GE(d, window_artery ? 0.85 : 0.9) << mode << " " << name;
    }
    for (const auto& [name, mean_mm] : r.mean_distance_mm) {
      // "Small compared with the voxel size" (issue 4): the mean |distance| within 0.35 voxel and 95%
      // of the vertices within 0.8 voxel. Marching cubes on a correct mask leaves up to half a voxel of
      // staircase before smoothing; measured 0.09–0.18 mm mean and 0.23–0.37 mm 95th percentile.
      EXPECT_LE(mean_mm, 0.35 * voxel_mm) << mode << " " << name;
      EXPECT_LE(r.distance_p95_mm.at(name), 0.8 * voxel_mm) << mode << " " << name;
    }
  }
  fs::remove_all(folder);
}

// A small liver (0.6 of adult size) keeps the test fast; its thinnest arteries (0.72 mm radius) are
// under 2 voxels across at the phantom's 0.8 mm voxels.
TEST(SegmentPhantom, MasksMatchTheTruth) { segment_phantom(0.6, false); }

TEST(SegmentPhantom, ObliquePhantomMasksMatchTheTruth) { segment_phantom(0.6, true); }

// The phantom's default size: adult calibres (arterial terminals of 1.2 mm radius, 3 voxels across).
TEST(SegmentPhantom, AdultSizePhantomMasksMatchTheTruth) { segment_phantom(1.0, false); }

}  // namespace
}  // namespace hepaflow
