// The phantom's truth against its image: the networks against the masks and the CT read back through
// ITK, the trees against the constraints they promise (Murray's law, counts, clearance), and the files
// against determinism and the image geometry asked for.
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <toml.hpp>
#include <vector>

#include "graph/network.h"
#include "phantom/command.h"
#include "phantom/image_io.h"
#include "phantom/phantom.h"
#include "pipeline/error.h"
#include "pipeline/manifest.h"
#include "pipeline/options.h"
#include "pipeline/progress.h"

namespace hepaflow {
namespace {

namespace fs = std::filesystem;
using Eigen::Vector3d;

fs::path temp_folder(const std::string& name) {
  return fs::temp_directory_path() / ("hepaflow-phantom-" + std::to_string(::getpid()) + "-" + name);
}

// A mask with its own world-to-voxel mapping, written out here from ITK's convention
// (world = origin + direction * diag(spacing) * index) rather than taken from the phantom's code.
struct TruthMask {
  Mask volume;
  Eigen::Matrix3d direction;
  Vector3d spacing;
  Vector3d origin;

  explicit TruthMask(const fs::path& file) : volume(read_nifti_uint8(file)) {
    const ImageGeometry& g = volume.geometry;
    for (int r = 0; r < 3; ++r) {
      spacing[r] = g.spacing_mm[r];
      origin[r] = g.origin_mm[r];
      for (int c = 0; c < 3; ++c) direction(r, c) = g.direction[3 * r + c];
    }
  }
  int nx() const { return static_cast<int>(volume.geometry.size[0]); }
  int ny() const { return static_cast<int>(volume.geometry.size[1]); }
  int nz() const { return static_cast<int>(volume.geometry.size[2]); }
  std::size_t index(int i, int j, int k) const {
    return static_cast<std::size_t>(i) +
           static_cast<std::size_t>(nx()) * (j + static_cast<std::size_t>(ny()) * k);
  }
  bool inside(int i, int j, int k) const {
    return i >= 0 && j >= 0 && k >= 0 && i < nx() && j < ny() && k < nz();
  }
  // The nearest voxel's value; 0 outside the image.
  int at_world(const Vector3d& p) const {
    const Vector3d n = (direction.transpose() * (p - origin)).cwiseQuotient(spacing);
    const int i = static_cast<int>(std::lround(n.x()));
    const int j = static_cast<int>(std::lround(n.y()));
    const int k = static_cast<int>(std::lround(n.z()));
    return inside(i, j, k) ? volume.voxels[index(i, j, k)] : 0;
  }
  Vector3d world(int i, int j, int k) const {
    return origin + direction * spacing.cwiseProduct(Vector3d(i, j, k));
  }
};

// Chebyshev dilation by `radius` voxels (separable running maximum along each axis).
std::vector<std::uint8_t> dilate(const TruthMask& m, std::vector<std::uint8_t> v, int radius) {
  const int n[3] = {m.nx(), m.ny(), m.nz()};
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<std::uint8_t> out(v.size(), 0);
    for (int k = 0; k < n[2]; ++k) {
      for (int j = 0; j < n[1]; ++j) {
        for (int i = 0; i < n[0]; ++i) {
          int c[3] = {i, j, k};
          std::uint8_t value = 0;
          for (int d = -radius; d <= radius && value == 0; ++d) {
            int q[3] = {c[0], c[1], c[2]};
            q[axis] += d;
            if (q[axis] < 0 || q[axis] >= n[axis]) continue;
            value = v[m.index(q[0], q[1], q[2])];
          }
          out[m.index(i, j, k)] = value;
        }
      }
    }
    v.swap(out);
  }
  return v;
}

std::vector<std::uint8_t> erode(const TruthMask& m, const std::vector<std::uint8_t>& v, int radius) {
  std::vector<std::uint8_t> inverse(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) inverse[i] = v[i] ? 0 : 1;
  std::vector<std::uint8_t> grown = dilate(m, inverse, radius);
  for (std::uint8_t& x : grown) x = x ? 0 : 1;
  return grown;
}

Vector3d position(const CenterlinePoint& p) { return Vector3d(p.position[0], p.position[1], p.position[2]); }

// The main case: small (size 0.6) so that the suite stays fast, 0.8 mm voxels as by default, oblique
// axes so that a mistake in the direction matrix cannot hide.
class PhantomCase : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    Progress::set_quiet(true);
    folder_ = temp_folder("case");
    fs::remove_all(folder_);
    options_.seed = 7;
    options_.size = 0.6;
    options_.voxel_size_mm = {0.8};
    options_.noise_hu = 10.0;
    options_.oblique = true;
    options_.margin_mm = 8.0;  // enough for the 4 mm shell of surroundings the HU test samples
    summary_ = make_phantom(options_, folder_);
    portal_ = read_network(folder_ / "truth/portal_vein.network.json");
    artery_ = read_network(folder_ / "truth/hepatic_artery.network.json");
  }
  static void TearDownTestSuite() { fs::remove_all(folder_); }

  static inline fs::path folder_;
  static inline PhantomOptions options_;
  static inline PhantomSummary summary_;
  static inline Network portal_;
  static inline Network artery_;
};

TEST_F(PhantomCase, TreesHaveTheRequiredStructure) {
  EXPECT_GE(portal_.vessels.size(), 40u);
  EXPECT_GE(artery_.vessels.size(), 15u);
  EXPECT_EQ(portal_.length_unit, LengthUnit::kMillimetre);
  EXPECT_EQ(portal_.frame, "LPS");
  // Inlet radii as asked; the tolerance is the rounding of the JSON numbers (none expected).
  EXPECT_NEAR(portal_.root().radius_in, options_.size * options_.portal_inlet_radius_mm, 1e-12);
  EXPECT_NEAR(artery_.root().radius_in, options_.size * options_.artery_inlet_radius_mm, 1e-12);
  for (const Network* tree : {&portal_, &artery_}) {
    bool has_trifurcation = false;
    for (const Vessel& v : tree->vessels) {
      SCOPED_TRACE(tree->name + " vessel " + std::to_string(v.id));
      if (v.children.size() == 3) has_trifurcation = true;
      EXPECT_TRUE(v.children.empty() || v.children.size() == 2 || v.children.size() == 3);
      if (v.is_terminal()) {
        EXPECT_GE(v.radius_out, 0.7);
        EXPECT_LE(v.radius_out, 1.5);
      } else {
        // Murray's law holds by construction up to rounding: 1e-9 relative is far above double
        // rounding (1e-16) and far below any modelling slip (a taper applied twice is 3 %).
        double sum_cubes = 0.0;
        for (int c : v.children) sum_cubes += std::pow(tree->vessels[c].radius_in, 3);
        EXPECT_NEAR(sum_cubes, std::pow(v.radius_out, 3), 1e-9 * std::pow(v.radius_out, 3));
      }
      // Breadth-first ids: children come after their parent, in increasing order, and a vessel's
      // children come after those of every vessel with a smaller id.
      for (std::size_t c = 1; c < v.children.size(); ++c) EXPECT_EQ(v.children[c], v.children[c - 1] + 1);
      if (v.parent) {
        EXPECT_LT(*v.parent, v.id);
      }
      if (v.id > 1) {
        EXPECT_GE(*v.parent, *tree->vessels[v.id - 1].parent);
      }
      // The centerline: starts where the parent ends, radius from radius_in to radius_out, length
      // its arc length (to 1e-9 relative: the sum is recomputed here in the same order), samples no
      // farther apart than a third of a voxel so the curve is smooth at the image's resolution.
      ASSERT_GE(v.points.size(), 5u);
      if (v.parent) {
        EXPECT_LT((position(v.points.front()) - position(tree->vessels[*v.parent].points.back())).norm(),
                  1e-9);
      }
      EXPECT_DOUBLE_EQ(v.points.front().radius, v.radius_in);
      EXPECT_DOUBLE_EQ(v.points.back().radius, v.radius_out);
      double arc_mm = 0.0;
      for (std::size_t k = 1; k < v.points.size(); ++k) {
        const double step_mm = (position(v.points[k]) - position(v.points[k - 1])).norm();
        EXPECT_LE(step_mm, 0.8 / 3.0);
        arc_mm += step_mm;
      }
      EXPECT_NEAR(v.length, arc_mm, 1e-9 * arc_mm);
    }
    EXPECT_TRUE(has_trifurcation) << tree->name;
  }
}

TEST_F(PhantomCase, VesselsAreCurved) {
  // Centerlines are smooth curves, not straight segments: the chord is shorter than the arc for most
  // vessels (by more than 0.1 %, far above rounding).
  int n_curved = 0;
  for (const Vessel& v : portal_.vessels) {
    const double chord_mm = (position(v.points.back()) - position(v.points.front())).norm();
    if (chord_mm < 0.999 * v.length) ++n_curved;
  }
  EXPECT_GT(n_curved, static_cast<int>(portal_.vessels.size()) / 2);
}

TEST_F(PhantomCase, ImageGeometryIsWrittenAsAsked) {
  const Image<std::int16_t> ct = read_nifti_int16(folder_ / "ct.nii.gz");
  // The expected rotation, from the angles documented in phantom.h.
  const double degree = std::numbers::pi / 180.0;
  const Eigen::Matrix3d expected = (Eigen::AngleAxisd(20.0 * degree, Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(-10.0 * degree, Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(15.0 * degree, Vector3d::UnitX()))
                                       .toRotationMatrix();
  // NIfTI stores spacing, origin and the affine as float32: 1e-5 relative covers that rounding.
  for (const char* name : {"ct.nii.gz", "truth/liver.mask.nii.gz", "truth/portal_vein.mask.nii.gz",
                           "truth/hepatic_artery.mask.nii.gz"}) {
    SCOPED_TRACE(name);
    const ImageGeometry g = read_nifti_uint8(folder_ / name).geometry;
    EXPECT_EQ(g.size, ct.geometry.size);
    for (int r = 0; r < 3; ++r) {
      EXPECT_NEAR(g.spacing_mm[r], 0.8, 1e-5);
      EXPECT_NEAR(g.origin_mm[r], ct.geometry.origin_mm[r], 1e-3);
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(g.direction[3 * r + c], expected(r, c), 1e-5);
    }
  }
  for (int a = 0; a < 3; ++a)
    EXPECT_EQ(ct.geometry.size[a], static_cast<std::size_t>(summary_.image_size[a]));
}

TEST_F(PhantomCase, CenterlinesLieInTheirMasksAndTheLiver) {
  const TruthMask liver(folder_ / "truth/liver.mask.nii.gz");
  const TruthMask portal(folder_ / "truth/portal_vein.mask.nii.gz");
  const TruthMask artery(folder_ / "truth/hepatic_artery.mask.nii.gz");
  // Every vessel is at least 0.7 mm thick, so the ball of radius r around a centerline point holds the
  // nearest voxel centre, which is at most sqrt(3)/2 * 0.8 = 0.69 mm away: that voxel is in the mask.
  // A wrong origin, spacing or direction moves the centerlines off their masks.
  for (const auto& [tree, mask] : {std::pair{&portal_, &portal}, std::pair{&artery_, &artery}}) {
    for (const Vessel& v : tree->vessels) {
      for (const CenterlinePoint& p : v.points) {
        ASSERT_EQ(mask->at_world(position(p)), 1) << tree->name << " vessel " << v.id;
        ASSERT_EQ(liver.at_world(position(p)), 1) << tree->name << " vessel " << v.id;
      }
    }
  }
  // Both trees are inside the liver, and the liver inside the field of view (no mask touches a face).
  std::size_t n_liver = 0;
  for (std::size_t i = 0; i < liver.volume.voxels.size(); ++i) {
    n_liver += liver.volume.voxels[i];
    if (portal.volume.voxels[i] || artery.volume.voxels[i]) {
      ASSERT_EQ(liver.volume.voxels[i], 1) << "voxel " << i;
    }
  }
  for (int k = 0; k < liver.nz(); k += liver.nz() - 1) {
    for (int j = 0; j < liver.ny(); ++j) {
      for (int i = 0; i < liver.nx(); ++i) ASSERT_EQ(liver.volume.voxels[liver.index(i, j, k)], 0);
    }
  }
  // The liver's volume against the two ellipsoids it is made of (4/3 pi abc each, scaled by 0.6^3):
  // their overlap is removed and the smooth union adds a fillet, so only 25 % agreement is claimed.
  const double ellipsoids_mm3 =
      4.0 / 3.0 * std::numbers::pi * (55.0 * 60.0 * 50.0 + 42.0 * 40.0 * 24.0) * std::pow(0.6, 3);
  const double liver_mm3 = static_cast<double>(n_liver) * std::pow(0.8, 3);
  EXPECT_NEAR(liver_mm3, ellipsoids_mm3, 0.25 * ellipsoids_mm3);
}

TEST_F(PhantomCase, MaskRadiusMatchesNetworkRadius) {
  const TruthMask portal(folder_ / "truth/portal_vein.mask.nii.gz");
  const TruthMask artery(folder_ / "truth/hepatic_artery.mask.nii.gz");
  const double voxel_mm = 0.8;
  double sum_error_mm = 0.0;
  int n_measured = 0;
  int n_vessels = 0;
  for (const auto& [tree, mask] : {std::pair{&portal_, &portal}, std::pair{&artery_, &artery}}) {
    for (const Vessel& v : tree->vessels) {
      ++n_vessels;
      // The first point, from the middle outwards over the central half of the vessel, where no other
      // vessel of the tree reaches into the disc the rays sweep (radius r + 2 voxels: the rays stop within
      // a voxel of r, and sample the nearest voxel; one voxel thick for the same reason): elsewhere the
      // mask's boundary belongs to that vessel too.
      auto crowded = [&](std::size_t k) {
        const Vector3d p = position(v.points[k]);
        const Vector3d t = (position(v.points[k + 1]) - position(v.points[k - 1])).normalized();
        for (const Vessel& other : tree->vessels) {
          if (other.id == v.id) continue;
          for (const CenterlinePoint& q : other.points) {
            const Vector3d d = position(q) - p;
            const double along_mm = std::abs(d.dot(t));
            const double across_mm = (d - d.dot(t) * t).norm();
            if (along_mm < q.radius + voxel_mm &&
                across_mm - q.radius < v.points[k].radius + 2.0 * voxel_mm) {
              return true;
            }
          }
        }
        return false;
      };
      const std::size_t n = v.points.size();
      std::size_t k = 0;
      for (std::size_t offset = 0; offset < n / 4 && k == 0; ++offset) {
        if (!crowded(n / 2 + offset))
          k = n / 2 + offset;
        else if (!crowded(n / 2 - offset))
          k = n / 2 - offset;
      }
      if (k == 0) continue;
      const Vector3d p = position(v.points[k]);
      const double r = v.points[k].radius;
      const Vector3d t = (position(v.points[k + 1]) - position(v.points[k - 1])).normalized();
      const Vector3d u = t.unitOrthogonal();
      const Vector3d w = t.cross(u);
      std::vector<double> radii;
      for (int m = 0; m < 8; ++m) {
        const double angle = 2.0 * std::numbers::pi * m / 8.0;
        const Vector3d ray = std::cos(angle) * u + std::sin(angle) * w;
        double rho = 0.0;
        while (rho < r + 4.0 * voxel_mm && mask->at_world(p + rho * ray) == 1) rho += 0.01;
        radii.push_back(rho);
      }
      std::nth_element(radii.begin(), radii.begin() + 4, radii.end());
      const double measured_mm = radii[4];
      // Nearest-voxel sampling puts each ray's boundary within half a voxel diagonal (sqrt(3)/2 *
      // 0.8 = 0.69 mm) of the true surface, plus the 0.01 mm step: one voxel bounds it.
      EXPECT_NEAR(measured_mm, r, voxel_mm) << tree->name << " vessel " << v.id;
      sum_error_mm += measured_mm - r;
      ++n_measured;
    }
  }
  // Most midpoints are free of neighbours, and the errors average out over many sub-voxel offsets: a
  // systematic error (radius off by a voxel, a mask drawn from the wrong radius) shows in the mean.
  EXPECT_GT(n_measured, n_vessels / 2);
  std::printf("mask radius: %d of %d vessels measured, mean error %.3f mm\n", n_measured, n_vessels,
              sum_error_mm / n_measured);
  EXPECT_LT(std::abs(sum_error_mm / n_measured), 0.25 * voxel_mm);
}

TEST_F(PhantomCase, TreesKeepTheirClearance) {
  // From the truth: surface-to-surface distance between every pair of centerline samples (the tubes
  // are the union of these balls, to within the sampling's sagitta, below 0.01 mm at 0.27 mm spacing).
  const double clearance_mm = 2.0 * 0.8;  // the two voxels
  double closest_mm = 1e9;
  for (const Vessel& a : portal_.vessels) {
    for (const CenterlinePoint& p : a.points) {
      for (const Vessel& b : artery_.vessels) {
        for (const CenterlinePoint& q : b.points) {
          closest_mm = std::min(closest_mm, (position(p) - position(q)).norm() - p.radius - q.radius);
        }
      }
    }
  }
  EXPECT_GE(closest_mm, clearance_mm);
  // In the masks: surfaces 1.6 mm apart keep the voxel centres inside them more than one voxel apart
  // along every axis, so no artery voxel has a portal voxel among its 26 neighbours.
  const TruthMask portal(folder_ / "truth/portal_vein.mask.nii.gz");
  const TruthMask artery(folder_ / "truth/hepatic_artery.mask.nii.gz");
  const std::vector<std::uint8_t> near_artery = dilate(artery, artery.volume.voxels, 1);
  std::size_t n_touching = 0;
  for (std::size_t i = 0; i < near_artery.size(); ++i)
    n_touching += near_artery[i] && portal.volume.voxels[i];
  EXPECT_EQ(n_touching, 0u);
}

TEST_F(PhantomCase, HounsfieldUnitsAreOrderedAndWindowsSeparate) {
  const Image<std::int16_t> ct = read_nifti_int16(folder_ / "ct.nii.gz");
  const TruthMask liver(folder_ / "truth/liver.mask.nii.gz");
  const TruthMask portal(folder_ / "truth/portal_vein.mask.nii.gz");
  const TruthMask artery(folder_ / "truth/hepatic_artery.mask.nii.gz");
  std::vector<std::uint8_t> vessels(liver.volume.voxels.size());
  for (std::size_t i = 0; i < vessels.size(); ++i)
    vessels[i] = portal.volume.voxels[i] | artery.volume.voxels[i];
  // Interiors, away from partial volume and blur: vessels eroded by one voxel; parenchyma two voxels
  // inside the liver and two away from any vessel; surroundings three to five voxels outside the liver
  // (within the 6 mm of muscle between liver and fat at this size).
  const std::vector<std::uint8_t> portal_core = erode(portal, portal.volume.voxels, 1);
  const std::vector<std::uint8_t> artery_core = erode(artery, artery.volume.voxels, 1);
  const std::vector<std::uint8_t> liver_core = erode(liver, liver.volume.voxels, 2);
  const std::vector<std::uint8_t> near_vessels = dilate(liver, vessels, 2);
  const std::vector<std::uint8_t> near_liver_3 = dilate(liver, liver.volume.voxels, 2);
  const std::vector<std::uint8_t> near_liver_5 = dilate(liver, liver.volume.voxels, 5);
  struct Stats {
    double sum = 0.0;
    std::size_t n = 0;
    std::size_t n_in_window = 0;
    double mean() const { return sum / static_cast<double>(n); }
  };
  Stats p, a, l, s;
  const auto toml_data = toml::parse((folder_ / "truth/seeds.toml").string());
  const auto vessel_window = toml::find<std::vector<double>>(toml_data, "windows_hu", "vessels");
  const auto liver_window = toml::find<std::vector<double>>(toml_data, "windows_hu", "liver");
  auto add = [](Stats& st, double hu, const std::vector<double>& window) {
    st.sum += hu;
    ++st.n;
    st.n_in_window += hu >= window[0] && hu <= window[1];
  };
  for (std::size_t i = 0; i < ct.voxels.size(); ++i) {
    const double hu = ct.voxels[i];
    if (portal_core[i]) add(p, hu, vessel_window);
    if (artery_core[i]) add(a, hu, vessel_window);
    if (liver_core[i] && !near_vessels[i]) add(l, hu, vessel_window);
    if (near_liver_5[i] && !near_liver_3[i]) add(s, hu, liver_window);
  }
  ASSERT_GT(p.n, 100u);
  ASSERT_GT(a.n, 10u);
  ASSERT_GT(l.n, 1000u);
  ASSERT_GT(s.n, 1000u);
  // The nominal values, each within 20 HU: the blur lowers small vessels' cores, the noise (SD 10 HU)
  // averages out over hundreds of voxels.
  EXPECT_NEAR(p.mean(), options_.portal_hu, 20.0);
  EXPECT_NEAR(a.mean(), options_.artery_hu, 30.0);
  EXPECT_NEAR(l.mean(), options_.liver_hu, 5.0);
  EXPECT_NEAR(s.mean(), options_.soft_tissue_hu, 10.0);
  EXPECT_GT(a.mean(), p.mean());
  EXPECT_GT(p.mean(), l.mean());
  EXPECT_GT(l.mean(), s.mean());
  // The windows stated in seeds.toml separate the structures: the vessel window holds the vessel cores
  // (95 %: the thinnest vessels' cores are lowered by the blur) and almost no parenchyma (the window
  // starts 5 noise SDs above it), the liver window excludes the surroundings.
  EXPECT_GT(static_cast<double>(p.n_in_window) / p.n, 0.95);
  EXPECT_LT(static_cast<double>(l.n_in_window) / l.n, 0.001);
  EXPECT_LT(static_cast<double>(s.n_in_window) / s.n, 0.01);
}

TEST_F(PhantomCase, SeedsLieInsideTheirStructures) {
  const auto seeds = toml::parse((folder_ / "truth/seeds.toml").string());
  const TruthMask liver(folder_ / "truth/liver.mask.nii.gz");
  const TruthMask portal(folder_ / "truth/portal_vein.mask.nii.gz");
  const TruthMask artery(folder_ / "truth/hepatic_artery.mask.nii.gz");
  auto seed = [&](const char* name) {
    const auto xyz = toml::find<std::vector<double>>(seeds, "seeds", name);
    return Vector3d(xyz.at(0), xyz.at(1), xyz.at(2));
  };
  EXPECT_EQ(portal.at_world(seed("portal_vein")), 1);
  EXPECT_EQ(artery.at_world(seed("hepatic_artery")), 1);
  EXPECT_EQ(liver.at_world(seed("liver")), 1);
  EXPECT_EQ(portal.at_world(seed("liver")), 0);
  EXPECT_EQ(artery.at_world(seed("liver")), 0);
}

TEST_F(PhantomCase, TissuePointsAreParenchymaVoxelCentres) {
  std::ifstream in(folder_ / "truth/tissue.ply", std::ios::binary);
  ASSERT_TRUE(in);
  std::string line;
  std::size_t n_points = 0;
  bool states_units = false;
  while (std::getline(in, line) && line != "end_header") {
    if (line.rfind("element vertex ", 0) == 0) n_points = std::stoul(line.substr(15));
    if (line == "comment units mm") states_units = true;
  }
  EXPECT_TRUE(states_units);
  ASSERT_GT(n_points, 1000u);
  const TruthMask liver(folder_ / "truth/liver.mask.nii.gz");
  const TruthMask portal(folder_ / "truth/portal_vein.mask.nii.gz");
  const TruthMask artery(folder_ / "truth/hepatic_artery.mask.nii.gz");
  std::vector<float> xyz(3 * n_points);
  in.read(reinterpret_cast<char*>(xyz.data()), static_cast<std::streamsize>(xyz.size() * sizeof(float)));
  ASSERT_EQ(in.gcount(), static_cast<std::streamsize>(xyz.size() * sizeof(float)));
  for (std::size_t i = 0; i < n_points; ++i) {
    const Vector3d p(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    ASSERT_EQ(liver.at_world(p), 1) << "point " << i;
    ASSERT_EQ(portal.at_world(p) + artery.at_world(p), 0) << "point " << i;
  }
  // Every third voxel along each axis: about 1/27 of the parenchyma voxels (within 10 %: the lattice's
  // phase against the liver's boundary).
  std::size_t n_parenchyma = 0;
  for (std::size_t i = 0; i < liver.volume.voxels.size(); ++i) {
    n_parenchyma += liver.volume.voxels[i] && !portal.volume.voxels[i] && !artery.volume.voxels[i];
  }
  EXPECT_NEAR(static_cast<double>(n_points), n_parenchyma / 27.0, 0.1 * n_parenchyma / 27.0);
}

TEST_F(PhantomCase, ManifestRecordsTheStage) {
  const Manifest manifest = Manifest::load(folder_ / "manifest.json");
  const StageRecord* record = manifest.find("phantom");
  ASSERT_NE(record, nullptr);
  EXPECT_EQ(record->options.at("seed"), 7);
  for (const std::string& output : record->outputs) EXPECT_TRUE(fs::exists(folder_ / output)) << output;
}

// Same seed, same files; another seed, another image. Small and anisotropic to be quick and to check
// that three spacings are written in their order. The field of view depends on the size and voxel
// size only, so both seeds give the same image dimensions.
TEST(Phantom, IsDeterministicAndWritesAnisotropicSpacing) {
  Progress::set_quiet(true);
  PhantomOptions options;
  options.size = 0.6;
  options.voxel_size_mm = {0.8, 0.9, 1.0};
  options.seed = 3;
  const fs::path a = temp_folder("a"), b = temp_folder("b"), c = temp_folder("c");
  for (const fs::path& f : {a, b, c}) fs::remove_all(f);
  make_phantom(options, a);
  make_phantom(options, b);
  // The other seed goes through the command line, so that the flags are exercised too.
  CLI::App app;
  setup_phantom_command(app);
  app.parse("--output " + c.string() + " --seed 4 --size 0.6 --voxel-size 0.8,0.9,1.0", false);
  EXPECT_EQ(read_nifti_int16(c / "ct.nii.gz").geometry.size, read_nifti_int16(a / "ct.nii.gz").geometry.size);
  for (const char* name : {"ct.nii.gz", "truth/portal_vein.network.json", "truth/hepatic_artery.network.json",
                           "truth/tissue.ply", "truth/seeds.toml"}) {
    EXPECT_EQ(sha256_of_file(a / name), sha256_of_file(b / name)) << name;
  }
  EXPECT_NE(sha256_of_file(a / "ct.nii.gz"), sha256_of_file(c / "ct.nii.gz"));
  EXPECT_NE(sha256_of_file(a / "truth/portal_vein.network.json"),
            sha256_of_file(c / "truth/portal_vein.network.json"));
  const ImageGeometry g = read_nifti_int16(a / "ct.nii.gz").geometry;
  EXPECT_NEAR(g.spacing_mm[0], 0.8, 1e-5);
  EXPECT_NEAR(g.spacing_mm[1], 0.9, 1e-5);
  EXPECT_NEAR(g.spacing_mm[2], 1.0, 1e-5);
  for (int r = 0; r < 3; ++r) {
    for (int col = 0; col < 3; ++col) EXPECT_NEAR(g.direction[3 * r + col], r == col ? 1.0 : 0.0, 1e-6);
  }
  for (const fs::path& f : {a, b, c}) fs::remove_all(f);
}

// Coarse voxels widen the clearances (they are counted in voxels): at 1 mm the adult portal tree finds
// no seed whose every terminal is at most 2 mm, and the second round lets a few end thicker (up to
// twice that) instead of failing; every vessel still meets the least counts and the calibre bounds.
TEST(Phantom, CoarseVoxelsStillGrowBothTrees) {
  Progress::set_quiet(true);
  PhantomOptions options;
  options.voxel_size_mm = {1.0};
  const PhantomTrees trees = grow_phantom_trees(options);
  EXPECT_GE(static_cast<int>(trees.portal_vein.vessels.size()), options.min_portal_vessels);
  EXPECT_GE(static_cast<int>(trees.hepatic_artery.vessels.size()), options.min_artery_vessels);
  for (int terminal : trees.portal_vein.terminal_ids()) {
    EXPECT_LE(trees.portal_vein.vessels[static_cast<std::size_t>(terminal)].radius_out,
              2.0 * options.portal_terminal_radius_mm + 1e-9);
  }
}

// Issue 16 (found by scripts/bad_input_sweep.sh): a margin of 1e300 mm was exit 3 (a vector beyond
// max_size), a large one would take all memory; the grid's size is estimated before anything is
// allocated and refused with the estimate.
TEST(Phantom, RefusesAGridTooLargeBeforeAllocatingIt) {
  Progress::set_quiet(true);
  PhantomOptions options;
  options.size = 0.4;
  options.voxel_size_mm = {1.2};
  options.min_portal_vessels = 5;
  options.min_artery_vessels = 3;
  options.margin_mm = 1e4;  // 20 m of field of view: about 4.6e12 voxels at 1.2 mm
  const fs::path folder = temp_folder("too_large");
  try {
    make_phantom(options, folder);
    FAIL() << "a 20 m field of view was accepted";
  } catch (const OptionError& e) {
    const std::string message = e.as_flags().what();
    EXPECT_EQ(message.rfind("--margin: ", 0), 0u) << message;
    EXPECT_NE(message.find("voxels"), std::string::npos) << message;
  }
  EXPECT_FALSE(fs::exists(folder / "ct.nii.gz"));
  fs::remove_all(folder);
}

// A bad value names its option by the declared key, which the command line writes as the flag.
TEST(Phantom, RejectsBadOptions) {
  auto as_flags = [](const PhantomOptions& options) -> std::string {
    try {
      options.check();
    } catch (const OptionError& e) {
      return e.as_flags().what();
    }
    return "accepted";
  };
  PhantomOptions options;
  options.voxel_size_mm = {0.8, 0.8};
  EXPECT_EQ(as_flags(options), "--voxel-size: needs one value or three (i,j,k), got 2");
  options = PhantomOptions();
  options.voxel_size_mm = {-1.0};
  EXPECT_EQ(as_flags(options), "--voxel-size: must lie in (0.05, 5] mm");
  options = PhantomOptions();
  options.noise_hu = -1.0;
  EXPECT_EQ(as_flags(options), "--noise: must lie in [0, 1000] HU");
  options.noise_hu = 1e300;
  EXPECT_EQ(as_flags(options), "--noise: must lie in [0, 1000] HU");
  options = PhantomOptions();
  options.psf_sigma_mm = 1e300;
  EXPECT_EQ(as_flags(options), "--psf-sigma: must be at most 20 mm");
  options = PhantomOptions();
  options.portal_terminal_radius_mm = 7.0;
  EXPECT_EQ(as_flags(options), "--portal-terminal-radius: must lie in [0.3 mm, --portal-inlet-radius)");
  // Issue 16: a gap of 1e300 voxels and a billion vessels were tried 80 times and refused naming neither
  // option ("no tree in 80 attempts satisfies the constraints").
  options = PhantomOptions();
  options.clearance_voxels = 1e300;
  EXPECT_EQ(as_flags(options), "--clearance-voxels: must lie in [0, 20] voxels, got 1e+300");
  options = PhantomOptions();
  options.min_portal_vessels = 1'000'000'000;
  EXPECT_EQ(as_flags(options), "--min-portal-vessels: must lie in [1, 10000]");
  // The order of the intensities is about several options at once: a plain Error.
  options = PhantomOptions();
  options.liver_hu = 300.0;
  try {
    options.check();
    FAIL() << "accepted a liver brighter than the portal vein";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("HU values must increase"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hepaflow
