#include "phantom/phantom.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <optional>

#include "graph/network.h"
#include "phantom/image_io.h"
#include "phantom/liver_shape.h"
#include "phantom/random.h"
#include "phantom/rasterizer.h"
#include "phantom/tree_generator.h"
#include "pipeline/atomic_file.h"
#include "pipeline/error.h"
#include "pipeline/format.h"
#include "pipeline/manifest.h"
#include "pipeline/options.h"
#include "pipeline/progress.h"

namespace hepaflow {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;
constexpr float kFar = std::numeric_limits<float>::infinity();

Eigen::Vector3d voxel_size(const PhantomOptions& options) {
  if (options.voxel_size_mm.size() == 1) return Eigen::Vector3d::Constant(options.voxel_size_mm[0]);
  return Eigen::Vector3d(options.voxel_size_mm[0], options.voxel_size_mm[1], options.voxel_size_mm[2]);
}

// Grows a tree, trying successive derived seeds until one satisfies every constraint and has at least
// `min_vessels` vessels. When no seed lets every terminal be thin (coarse voxels widen the clearances,
// large calibres crowd the liver), a second round lets vessels that find no room for their daughters
// end at up to twice the terminal radius: a tree with a few thick terminals, rather than no phantom.
Network grow_with_retries(TreeSpec spec, const Anatomy& anatomy, const TubeIndex& others,
                          const Clearances& clearances, std::uint64_t seed, int min_vessels,
                          const std::string& min_vessels_flag, const Eigen::Vector3d& inlet_offset_axis,
                          double inlet_offset_mm) {
  constexpr int kAttempts = 40;
  constexpr int kRounds = 2;
  std::string failure;
  Progress progress("phantom: grow " + spec.name, static_cast<std::size_t>(kRounds) * kAttempts);
  const Eigen::Vector3d base_inlet = spec.inlet_mm;
  const double strict_terminal_mm = spec.max_terminal_radius_mm;
  for (int attempt = 0; attempt < kRounds * kAttempts; ++attempt) {
    if (attempt == kAttempts) {
      spec.max_terminal_radius_mm = 2.0 * strict_terminal_mm;
      std::fprintf(stderr,
                   "phantom: %s: no tree in %d attempts keeps every terminal at or below %.2f mm (last: %s); "
                   "allowing terminals up to %.2f mm\n",
                   spec.name.c_str(), kAttempts, strict_terminal_mm, failure.c_str(),
                   spec.max_terminal_radius_mm);
    }
    if (inlet_offset_mm > 0.0) {
      // Each attempt also moves the inlet around the given axis, in case the first place is taken.
      const Eigen::Vector3d radial = inlet_offset_axis.unitOrthogonal();
      spec.inlet_mm =
          base_inlet +
          inlet_offset_mm * (Eigen::AngleAxisd(attempt * 40.0 * kDegree, inlet_offset_axis) * radial);
    }
    std::optional<Network> tree = grow_tree(spec, anatomy, others, clearances,
                                            derive_seed(seed, static_cast<std::uint64_t>(attempt)), failure);
    progress.advance();
    if (tree && static_cast<int>(tree->vessels.size()) >= min_vessels) {
      progress.finish();
      return *tree;
    }
    if (tree) {
      failure = spec.name + ": only " + std::to_string(tree->vessels.size()) + " vessels, fewer than " +
                min_vessels_flag + " " + std::to_string(min_vessels);
    }
  }
  throw Error("", spec.name,
              "no tree in " + std::to_string(kRounds * kAttempts) +
                  " attempts satisfies the constraints (last: " + failure +
                  "); try another seed, a larger --size, smaller voxels, a smaller --clearance-voxels or a "
                  "smaller " +
                  min_vessels_flag);
}

std::string format_point(const Eigen::Vector3d& p) {
  char text[128];
  std::snprintf(text, sizeof text, "[%.4f, %.4f, %.4f]", p.x(), p.y(), p.z());
  return text;
}

// A point inside a tree's inlet: on the root's centerline, two inlet radii (or half the root) along.
Eigen::Vector3d inlet_seed(const Network& tree) {
  const Vessel& root = tree.root();
  const double wanted_mm = std::min(2.0 * root.radius_in, 0.5 * root.length);
  double s_mm = 0.0;
  for (std::size_t k = 1; k < root.points.size(); ++k) {
    const Eigen::Vector3d a(root.points[k - 1].position.data());
    Eigen::Vector3d b(root.points[k].position.data());
    s_mm += (b - a).norm();
    if (s_mm >= wanted_mm) return b;
  }
  return Eigen::Vector3d(root.points.back().position.data());
}

void write_tissue_ply(const std::filesystem::path& file, const std::vector<Eigen::Vector3f>& points,
                      int stride) {
  write_stream_atomically(
      file,
      [&](std::ostream& out) {
        out << "ply\nformat binary_little_endian 1.0\n"
            << "comment hepaflow phantom liver tissue: centres of every " << stride
            << "th voxel along each image axis inside the liver and outside both vessel trees\n"
            << "comment units mm\ncomment frame LPS\n"
            << "element vertex " << points.size()
            << "\nproperty float x\nproperty float y\nproperty float z\n"
            << "end_header\n";
        static_assert(std::endian::native == std::endian::little,
                      "the PLY writer assumes a little-endian host");
        for (const Eigen::Vector3f& p : points)
          out.write(reinterpret_cast<const char*>(p.data()), 3 * sizeof(float));
      },
      true);
}

}  // namespace

void PhantomOptions::check() const {
  require_option(voxel_size_mm.size() == 1 || voxel_size_mm.size() == 3, "voxel_size",
                 "needs one value or three (i,j,k), got " + std::to_string(voxel_size_mm.size()));
  for (double v : voxel_size_mm)
    require_option(v > 0.05 && v <= 5.0, "voxel_size", "must lie in (0.05, 5] mm");
  // A CT's noise is some 5-50 HU and its blur about a voxel: past 1000 HU of noise or 20 mm of blur
  // (a 1e300 written by mistake) the image is no CT of anything, and its int16 voxels saturate.
  require_option(noise_hu >= 0.0 && noise_hu <= 1000.0, "noise", "must lie in [0, 1000] HU");
  require_option(psf_sigma_mm <= 20.0, "psf_sigma", "must be at most 20 mm");
  require_option(size >= 0.3 && size <= 2.0, "size", "must lie in [0.3, 2]");
  require_option(psf_sigma_mm >= 0.0, "psf_sigma", "must be non-negative (mm)");
  require_option(margin_mm >= 0.0, "margin", "must be non-negative (mm)");
  require_option(tissue_stride >= 1, "tissue_stride", "must be at least 1");
  require_option(portal_inlet_radius_mm > 1.5 && portal_inlet_radius_mm <= 10.0, "portal_inlet_radius",
                 "must lie in (1.5, 10] mm");
  require_option(artery_inlet_radius_mm > 1.0 && artery_inlet_radius_mm <= 5.0, "artery_inlet_radius",
                 "must lie in (1, 5] mm");
  require_option(portal_terminal_radius_mm >= 0.3 && portal_terminal_radius_mm < portal_inlet_radius_mm,
                 "portal_terminal_radius", "must lie in [0.3 mm, {portal_inlet_radius})");
  require_option(artery_terminal_radius_mm >= 0.3 && artery_terminal_radius_mm < artery_inlet_radius_mm,
                 "artery_terminal_radius", "must lie in [0.3 mm, {artery_inlet_radius})");
  // The trees interleave inside one liver: a gap of tens of voxels between them leaves neither room
  // to branch, and no phantom grows more vessels than a few hundred (a tree ends at its terminal radius).
  constexpr double kWidestClearanceVoxels = 20.0;
  constexpr int kMostVessels = 10000;
  require_option(clearance_voxels >= 0.0 && clearance_voxels <= kWidestClearanceVoxels, "clearance_voxels",
                 "must lie in [0, " + format_number(kWidestClearanceVoxels) + "] voxels, got " +
                     format_number(clearance_voxels));
  require_option(min_portal_vessels >= 1 && min_portal_vessels <= kMostVessels, "min_portal_vessels",
                 "must lie in [1, " + std::to_string(kMostVessels) + "]");
  require_option(min_artery_vessels >= 1 && min_artery_vessels <= kMostVessels, "min_artery_vessels",
                 "must lie in [1, " + std::to_string(kMostVessels) + "]");
  require(air_hu < fat_hu && fat_hu < soft_tissue_hu && soft_tissue_hu < liver_hu && liver_hu < portal_hu &&
              portal_hu <= artery_hu,
          "HU values must increase: air < fat < soft tissue < liver < portal vein <= hepatic artery");
  require_option(air_hu >= -1024.0, "air_hu", "must be at least -1024 HU");
  require_option(artery_hu <= 3000.0, "artery_hu", "must be at most 3000 HU");
}

std::array<double, 9> oblique_direction() {
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(20.0 * kDegree, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(-10.0 * kDegree, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(15.0 * kDegree, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  return {r(0, 0), r(0, 1), r(0, 2), r(1, 0), r(1, 1), r(1, 2), r(2, 0), r(2, 1), r(2, 2)};
}

PhantomTrees grow_phantom_trees(const PhantomOptions& options) {
  options.check();
  const Anatomy anatomy(options.size);
  const double largest_voxel_mm = voxel_size(options).maxCoeff();
  Clearances clearances;
  clearances.other_tree_mm = options.clearance_voxels * largest_voxel_mm;
  clearances.self_mm = largest_voxel_mm;
  clearances.liver_margin_mm = std::max(1.5, largest_voxel_mm);
  // Calibres scale with the anatomy, like lengths (a smaller liver has thinner vessels).
  const double scale = options.size;

  TreeSpec portal;
  portal.name = "portal_vein";
  portal.inlet_mm = anatomy.hilum_mm();
  portal.inlet_direction = anatomy.hilum_direction();
  portal.inlet_radius_mm = scale * options.portal_inlet_radius_mm;
  portal.stop_radius_mm = scale * options.portal_terminal_radius_mm;
  portal.min_radius_mm = 0.47 * portal.stop_radius_mm;
  portal.max_terminal_radius_mm = portal.stop_radius_mm;
  portal.length_scale = options.size;
  portal.root_targets_mm = anatomy.territory_centres_mm();
  PhantomTrees trees;
  trees.portal_vein =
      grow_with_retries(portal, anatomy, TubeIndex(), clearances, derive_seed(options.seed, 1),
                        options.min_portal_vessels, "--min-portal-vessels", Eigen::Vector3d::UnitZ(), 0.0);

  TreeSpec artery = portal;
  artery.name = "hepatic_artery";
  artery.inlet_radius_mm = scale * options.artery_inlet_radius_mm;
  // Arteries branch on until a daughter would fall below their terminal radius.
  artery.stop_radius_mm = scale * options.artery_terminal_radius_mm;
  artery.min_radius_mm = artery.stop_radius_mm;
  artery.max_terminal_radius_mm = 2.14 * artery.stop_radius_mm;
  artery.taper = 0.02;
  artery.length_ratio_min = 6.0;
  artery.length_ratio_max = 11.0;
  artery.min_length_mm = 4.0;
  TubeIndex portal_index;
  portal_index.add_network(trees.portal_vein);
  // The artery enters beside the portal vein, one gap plus both radii away from its axis.
  const double offset_mm = portal.inlet_radius_mm + artery.inlet_radius_mm + clearances.other_tree_mm + 3.0;
  trees.hepatic_artery = grow_with_retries(artery, anatomy, portal_index, clearances,
                                           derive_seed(options.seed, 2), options.min_artery_vessels,
                                           "--min-artery-vessels", anatomy.hilum_direction(), offset_mm);
  return trees;
}

namespace {

// Most voxels a phantom CT may have: the CT, three masks and the distance fields beside them take
// about 20 bytes a voxel, so 2e8 is some 4 GB (the default phantom has about 5e6).
constexpr double kMaxPhantomVoxels = 2e8;

// Refuses, before anything is allocated, a grid that a margin or voxel size makes too large.
void require_grid_size(const AxisBox& box, const Eigen::Vector3d& spacing_mm) {
  const Eigen::Vector3d n_voxels = ((box.max_mm - box.min_mm).array() / spacing_mm.array()).ceil();
  const double total = n_voxels.prod();
  require_option(total <= kMaxPhantomVoxels, "margin",
                 "with {voxel_size} and {size} makes a CT of about " + format_number(total) + " voxels (" +
                     format_number(n_voxels.x()) + " x " + format_number(n_voxels.y()) + " x " +
                     format_number(n_voxels.z()) + "), more than " + format_number(kMaxPhantomVoxels) +
                     "; lower {margin} or {size}, or raise {voxel_size}");
}

// The image grid: the liver's box with the margin, axis-aligned or in the oblique orientation.
ImageGrid phantom_grid(const PhantomOptions& options, const Anatomy& anatomy,
                       const Eigen::Vector3d& spacing_mm) {
  AxisBox box = anatomy.liver_box();
  box.min_mm.array() -= options.margin_mm;
  box.max_mm.array() += options.margin_mm;
  require_grid_size(box, spacing_mm);
  Eigen::Matrix3d direction = Eigen::Matrix3d::Identity();
  if (options.oblique) {
    const std::array<double, 9> d = oblique_direction();
    direction = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d.data());
  }
  return grid_covering(box, spacing_mm, direction);
}

// The noise-free image and the truth drawn with it.
struct ComposedImage {
  Volume hu;
  Mask liver_mask;
  Mask portal_mask;
  Mask artery_mask;
  std::vector<Eigen::Vector3f> tissue_points;            // every tissue_stride-th parenchyma voxel centre
  Eigen::Vector3d liver_seed = Eigen::Vector3d::Zero();  // the parenchyma voxel farthest from all else
  double liver_seed_depth_mm = -1.0;
};

// A voxel's HU: the layers from the outside in, each blended over the one below by its partial volume.
double layered_hu(const PhantomOptions& options, const Anatomy& anatomy, const Eigen::Vector3d& p,
                  double liver_mm, float portal_mm, float artery_mm, double voxel_mm) {
  const double body_mm = anatomy.body_distance_mm(p);
  double value = options.air_hu;
  value += voxel_coverage(body_mm, voxel_mm) * (options.fat_hu - value);
  value += voxel_coverage(body_mm + anatomy.fat_thickness_mm(), voxel_mm) * (options.soft_tissue_hu - value);
  value += voxel_coverage(liver_mm, voxel_mm) * (options.liver_hu - value);
  value += voxel_coverage(portal_mm, voxel_mm) * (options.portal_hu - value);
  value += voxel_coverage(artery_mm, voxel_mm) * (options.artery_hu - value);
  return value;
}

// A parenchyma voxel (in the liver, outside both trees): a candidate for the liver seed, and a tissue
// point when it lies on the stride.
void add_parenchyma_voxel(const PhantomOptions& options, int i, int j, int k, const Eigen::Vector3d& p,
                          double liver_mm, float portal_mm, float artery_mm, ComposedImage& image) {
  const double depth_mm =
      std::min({-liver_mm, static_cast<double>(portal_mm), static_cast<double>(artery_mm)});
  if (depth_mm > image.liver_seed_depth_mm) {
    image.liver_seed_depth_mm = depth_mm;
    image.liver_seed = p;
  }
  const int stride = options.tissue_stride;
  if (i % stride == 0 && j % stride == 0 && k % stride == 0)
    image.tissue_points.emplace_back(p.cast<float>());
}

// The anatomy and both trees as signed distances, turned into HU and the truth masks voxel by voxel.
ComposedImage compose_image(const PhantomOptions& options, const Anatomy& anatomy, const ImageGrid& grid,
                            const PhantomTrees& trees, double largest_voxel_mm, double voxel_mm) {
  const std::size_t n_voxels = grid.n_voxels();
  std::vector<float> portal_distance(n_voxels, kFar);
  std::vector<float> artery_distance(n_voxels, kFar);
  rasterize_tubes(grid, trees.portal_vein, largest_voxel_mm, portal_distance);
  rasterize_tubes(grid, trees.hepatic_artery, largest_voxel_mm, artery_distance);

  ComposedImage image{Volume{grid.geometry(), std::vector<float>(n_voxels)},
                      Mask{grid.geometry(), std::vector<std::uint8_t>(n_voxels, 0)},
                      Mask{grid.geometry(), std::vector<std::uint8_t>(n_voxels, 0)},
                      Mask{grid.geometry(), std::vector<std::uint8_t>(n_voxels, 0)},
                      {},
                      Eigen::Vector3d::Zero(),
                      -1.0};
  Progress progress("phantom: compose", static_cast<std::size_t>(grid.size[2]));
  for (int k = 0; k < grid.size[2]; ++k) {
    for (int j = 0; j < grid.size[1]; ++j) {
      for (int i = 0; i < grid.size[0]; ++i) {
        const std::size_t idx = grid.linear_index(i, j, k);
        const Eigen::Vector3d p = grid.world_mm(Eigen::Vector3d(i, j, k));
        const double liver_mm = anatomy.liver_distance_mm(p);
        const float portal_mm = portal_distance[idx];
        const float artery_mm = artery_distance[idx];
        image.hu.voxels[idx] =
            static_cast<float>(layered_hu(options, anatomy, p, liver_mm, portal_mm, artery_mm, voxel_mm));
        const bool in_liver = liver_mm < 0.0;
        const bool in_portal = portal_mm < 0.0f;
        const bool in_artery = artery_mm < 0.0f;
        image.liver_mask.voxels[idx] = in_liver ? 1 : 0;
        image.portal_mask.voxels[idx] = in_portal ? 1 : 0;
        image.artery_mask.voxels[idx] = in_artery ? 1 : 0;
        if (in_liver && !in_portal && !in_artery)
          add_parenchyma_voxel(options, i, j, k, p, liver_mm, portal_mm, artery_mm, image);
      }
    }
    progress.advance();
  }
  return image;
}

// The scanner: point-spread function, noise, quantisation to the int16 range of CT.
Image<std::int16_t> scan(const PhantomOptions& options, const ImageGrid& grid, Volume& hu) {
  if (options.psf_sigma_mm > 0.0) gaussian_blur(hu, options.psf_sigma_mm);
  const std::size_t n_voxels = grid.n_voxels();
  Image<std::int16_t> ct{grid.geometry(), std::vector<std::int16_t>(n_voxels)};
  PhantomRandom noise(derive_seed(options.seed, 3));
  Progress progress("phantom: noise", static_cast<std::size_t>(grid.size[2]));
  const std::size_t slice = static_cast<std::size_t>(grid.size[0]) * static_cast<std::size_t>(grid.size[1]);
  for (std::size_t idx = 0; idx < n_voxels; ++idx) {
    const double value = hu.voxels[idx] + options.noise_hu * noise.normal();
    ct.voxels[idx] = static_cast<std::int16_t>(std::clamp(std::lround(value), -1024L, 3071L));
    if ((idx + 1) % slice == 0) progress.advance();
  }
  return ct;
}

// truth/seeds.toml: a point inside each structure, and HU windows that separate the structures in this
// image (halfway between the neighbouring tissues).
void write_seeds(const std::filesystem::path& file, const PhantomOptions& options, const PhantomTrees& trees,
                 const Eigen::Vector3d& liver_seed) {
  const double vessel_low_hu = 0.5 * (options.liver_hu + options.portal_hu);
  const double liver_low_hu = 0.5 * (options.soft_tissue_hu + options.liver_hu);
  const double high_hu = options.artery_hu + 150.0;
  char windows[512];
  std::snprintf(windows, sizeof windows,
                "\n[windows_hu]\n"
                "# HU windows that separate the structures in this phantom. The paper's vessel window\n"
                "# (28.05-255 HU) would take in the parenchyma here, which is enhanced to %.0f HU.\n"
                "vessels = [%.1f, %.1f]\nliver = [%.1f, %.1f]\n",
                options.liver_hu, vessel_low_hu, high_hu, liver_low_hu, high_hu);
  write_text_atomically(
      file,
      "# Seed points of the hepaflow phantom, LPS millimetres: each lies inside its structure.\n"
      "length_unit = \"mm\"\nframe = \"LPS\"\n\n[seeds]\nportal_vein = " +
          format_point(inlet_seed(trees.portal_vein)) +
          "\nhepatic_artery = " + format_point(inlet_seed(trees.hepatic_artery)) +
          "\nliver = " + format_point(liver_seed) + "\n" + windows);
}

// Everything under truth/: the networks (tagged with the generator and seed), the masks, the tissue
// points and the seeds.
void write_truth(const std::filesystem::path& truth, const PhantomOptions& options, const PhantomTrees& trees,
                 const ComposedImage& image) {
  Network portal_out = trees.portal_vein;
  Network artery_out = trees.hepatic_artery;
  for (Network* network : {&portal_out, &artery_out}) {
    network->extra["generator"] = "hepaflow phantom";
    network->extra["seed"] = options.seed;
  }
  write_network(truth / "portal_vein.network.json", portal_out);
  write_network(truth / "hepatic_artery.network.json", artery_out);
  write_nifti(truth / "liver.mask.nii.gz", image.liver_mask, "hepaflow phantom liver mask (1 inside)");
  write_nifti(truth / "portal_vein.mask.nii.gz", image.portal_mask,
              "hepaflow phantom portal vein mask (1 inside)");
  write_nifti(truth / "hepatic_artery.mask.nii.gz", image.artery_mask,
              "hepaflow phantom hepatic artery mask (1 inside)");
  write_tissue_ply(truth / "tissue.ply", image.tissue_points, options.tissue_stride);
  write_seeds(truth / "seeds.toml", options, trees, image.liver_seed);
}

void record_phantom_stage(const std::filesystem::path& output_folder, const PhantomOptions& options,
                          double wall_time_s) {
  StageRecord record;
  record.stage = "phantom";
  record.options = options_to_json(options);
  record.outputs = {"ct.nii.gz",
                    "truth/portal_vein.network.json",
                    "truth/hepatic_artery.network.json",
                    "truth/liver.mask.nii.gz",
                    "truth/portal_vein.mask.nii.gz",
                    "truth/hepatic_artery.mask.nii.gz",
                    "truth/tissue.ply",
                    "truth/seeds.toml"};
  record.wall_time_s = wall_time_s;
  record_standalone_stage(output_folder, record);
}

}  // namespace

PhantomSummary make_phantom(const PhantomOptions& options, const std::filesystem::path& output_folder) {
  options.check();
  const auto start = std::chrono::steady_clock::now();
  const Anatomy anatomy(options.size);
  const Eigen::Vector3d spacing_mm = voxel_size(options);
  const double largest_voxel_mm = spacing_mm.maxCoeff();
  const double voxel_mm = std::cbrt(spacing_mm.prod());

  const PhantomTrees trees = grow_phantom_trees(options);
  const ImageGrid grid = phantom_grid(options, anatomy, spacing_mm);
  ComposedImage image = compose_image(options, anatomy, grid, trees, largest_voxel_mm, voxel_mm);
  const Image<std::int16_t> ct = scan(options, grid, image.hu);

  write_truth(output_folder / "truth", options, trees, image);
  write_nifti(output_folder / "ct.nii.gz", ct, "hepaflow phantom CT, HU");

  PhantomSummary summary;
  summary.n_portal_vessels = static_cast<int>(trees.portal_vein.vessels.size());
  summary.n_artery_vessels = static_cast<int>(trees.hepatic_artery.vessels.size());
  summary.image_size = grid.size;
  summary.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  record_phantom_stage(output_folder, options, summary.wall_time_s);
  return summary;
}

}  // namespace hepaflow
