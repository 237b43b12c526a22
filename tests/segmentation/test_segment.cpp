// The segment stage on synthetic volumes with analytic truth: masks (Dice), islanding, cutting,
// surfaces (closed 2-manifold, distance to the analytic surface, outward orientation), tissue points,
// the driver's outputs and its option parsing.
#include <gtest/gtest.h>
#include <vtkPLYReader.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/imgcodecs.hpp>

#include "pipeline/atomic_file.h"
#include "pipeline/error.h"
#include "pipeline/options.h"
#include "pipeline/progress.h"
#include "segmentation/qc_images.h"
#include "segmentation/segment.h"
#include "segmentation/segment_command.h"
#include "segmentation/surface_extraction.h"
#include "segmentation/threshold.h"
#include "segmentation/tissue.h"
#include "segmentation/volume_io.h"
#include "tests/segmentation/segment_phantoms.h"

namespace hepaflow {
namespace {

using test::Vec3;

// Vessel 200 HU on tissue at 0 HU with 10 HU noise: the window's lower bound of 100 HU is the
// partial-volume midpoint, where a voxel is in iff about half of it is inside the shape, i.e. iff its
// centre is (to within the boundary's curvature) inside: the analytic truth.
constexpr double kTissueHu = 0.0;
constexpr double kVesselHu = 200.0;
constexpr double kNoiseHu = 10.0;

// Three disconnected objects in an anisotropic, rotated grid: a sphere, a tube and a small blob.
struct Scene {
  ImageGeometry grid = test::centred_grid({64, 60, 40}, {0.8, 0.9, 1.3}, test::rotated_direction(0.35, 0.5),
                                          {10.0, -20.0, 30.0});
  Vec3 sphere_centre{12.0, -18.0, 31.0};
  double sphere_radius_mm = 8.0;
  Vec3 tube_a{-8.0, -30.0, 26.0};
  Vec3 tube_b{-6.0, -8.0, 38.0};
  double tube_radius_mm = 2.5;
  Vec3 blob_centre{22.0, -34.0, 24.0};
  double blob_radius_mm = 3.0;

  test::Shape sphere() const { return test::sphere(sphere_centre, sphere_radius_mm); }
  test::Shape tube() const { return test::tube(tube_a, tube_b, tube_radius_mm); }
  test::Shape blob() const { return test::sphere(blob_centre, blob_radius_mm); }
  Volume ct() const {
    return test::render_ct(grid, kTissueHu, {{sphere(), kVesselHu}, {tube(), kVesselHu}, {blob(), kVesselHu}},
                           kNoiseHu);
  }
};

StructureSpec vessel_structure(std::vector<std::array<double, 3>> seeds) {
  StructureSpec s;
  s.name = "vessels";
  s.lower = 100.0;
  s.upper = 1000.0;
  s.seeds_mm = std::move(seeds);
  return s;
}

std::size_t overlap(const Mask& mask, const Mask& truth) {
  std::size_t n = 0;
  for (std::size_t idx = 0; idx < mask.voxels.size(); ++idx) n += mask.voxels[idx] & truth.voxels[idx];
  return n;
}

class SegmentTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { Progress::set_quiet(true); }
};

TEST_F(SegmentTest, GeometryMapsIndexToLpsAndBack) {
  const Scene scene;
  const Vec3 index{3.0, 17.5, 22.25};
  const Vec3 x = scene.grid.physical_from_index(index);
  const Vec3 back = scene.grid.index_from_physical(x);
  // Pure floating-point round trip through a 3×3 inverse: 1e-9 voxel.
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(back[a], index[a], 1e-9);
  // Voxel volume is the product of the spacings for an orthonormal direction (1e-12 relative).
  EXPECT_NEAR(scene.grid.voxel_volume_mm3(), 0.8 * 0.9 * 1.3, 1e-12);
}

TEST_F(SegmentTest, SeededIslandingKeepsSeededComponentsAndDropsTheBlob) {
  const Scene scene;
  const Volume ct = scene.ct();
  const Mask sphere_truth = test::truth_mask(scene.grid, scene.sphere());
  const Mask tube_truth = test::truth_mask(scene.grid, scene.tube());
  const Mask blob_truth = test::truth_mask(scene.grid, scene.blob());
  Mask both_truth = sphere_truth;
  for (std::size_t idx = 0; idx < both_truth.voxels.size(); ++idx)
    both_truth.voxels[idx] |= tube_truth.voxels[idx];

  const Vec3 tube_middle{(scene.tube_a[0] + scene.tube_b[0]) / 2, (scene.tube_a[1] + scene.tube_b[1]) / 2,
                         (scene.tube_a[2] + scene.tube_b[2]) / 2};
  const Mask both =
      segment_structure(ct, vessel_structure({scene.sphere_centre, tube_middle}), MaskCleanup{}, "ct");
  // Dice >= 0.9: thresholding at the partial-volume midpoint misclassifies only boundary voxels whose
  // covered fraction is within the noise (10 HU of 200 HU contrast, i.e. about 5 % of a voxel) of one
  // half; for objects 2.5–8 mm across voxels of ~1 mm, those are a small part of the volume.
  EXPECT_GE(test::dice(both, both_truth), 0.9);
  std::printf("measured: Dice(sphere + tube) = %.4f\n", test::dice(both, both_truth));
  EXPECT_EQ(overlap(both, blob_truth), 0u) << "the unseeded blob must be dropped";

  const Mask sphere_only =
      segment_structure(ct, vessel_structure({scene.sphere_centre}), MaskCleanup{}, "ct");
  EXPECT_GE(test::dice(sphere_only, sphere_truth), 0.9);
  EXPECT_EQ(overlap(sphere_only, tube_truth), 0u);
  EXPECT_EQ(overlap(sphere_only, blob_truth), 0u);

  // Without seeds the largest component is the sphere (2145 mm^3 vs 573 mm^3 for the tube).
  const Mask largest = segment_structure(ct, vessel_structure({}), MaskCleanup{}, "ct");
  EXPECT_GE(test::dice(largest, sphere_truth), 0.9);

  // Keeping every component of at least 200 mm^3 keeps sphere and tube, not the 113 mm^3 blob.
  MaskCleanup all;
  all.keep_largest = false;
  all.min_island_mm3 = 200.0;
  const Mask big = segment_structure(ct, vessel_structure({}), all, "ct");
  EXPECT_GE(test::dice(big, both_truth), 0.9);
  EXPECT_EQ(overlap(big, blob_truth), 0u);
}

TEST_F(SegmentTest, SeedOnTheWallSnapsToTheVessel) {
  const Scene scene;
  // A seed 0.3 mm outside the sphere's surface lies in a voxel that may be outside the window; it is
  // within one voxel of the sphere, so the sphere is found.
  const Vec3 seed{scene.sphere_centre[0] + scene.sphere_radius_mm + 0.3, scene.sphere_centre[1],
                  scene.sphere_centre[2]};
  const Mask mask = segment_structure(scene.ct(), vessel_structure({seed}), MaskCleanup{}, "ct");
  EXPECT_GE(test::dice(mask, test::truth_mask(scene.grid, scene.sphere())), 0.9);
}

TEST_F(SegmentTest, CuttingByRoiAndPlane) {
  const Scene scene;
  const Volume ct = scene.ct();
  // A cut plane through the sphere's centre with normal +S keeps the upper half only.
  StructureSpec upper = vessel_structure({});
  upper.cut_planes.push_back({scene.sphere_centre, {0.0, 0.0, 1.0}});
  const Mask half = segment_structure(ct, upper, MaskCleanup{}, "ct");
  const Vec3 c = scene.sphere_centre;
  const double r = scene.sphere_radius_mm;
  const Mask half_truth =
      test::truth_mask(scene.grid, [&](const Vec3& x) { return test::distance(x, c) <= r && x[2] >= c[2]; });
  EXPECT_GE(test::dice(half, half_truth), 0.9);

  // An ROI box around the blob alone, with no seeds: the blob is all that is left.
  StructureSpec boxed = vessel_structure({});
  const Vec3 b = scene.blob_centre;
  boxed.roi = RoiBox{{b[0] - 5, b[1] - 5, b[2] - 5}, {b[0] + 5, b[1] + 5, b[2] + 5}};
  const Mask blob = segment_structure(ct, boxed, MaskCleanup{}, "ct");
  EXPECT_GE(test::dice(blob, test::truth_mask(scene.grid, scene.blob())), 0.9);
}

TEST_F(SegmentTest, HoleFillingAndClosing) {
  const Scene scene;
  // A hollow sphere (shell 8 mm outside, 5 mm inside) seen through a window that excludes its inside.
  const Vec3 c = scene.sphere_centre;
  const Volume ct = test::render_ct(
      scene.grid, kTissueHu, {{test::sphere(c, 8.0), kVesselHu}, {test::sphere(c, 5.0), kTissueHu}}, 0.0);
  MaskCleanup cleanup;
  cleanup.fill_holes = false;
  const Mask shell = segment_structure(ct, vessel_structure({}), cleanup, "ct");
  EXPECT_GE(test::dice(shell, test::truth_mask(scene.grid,
                                               [&](const Vec3& x) {
                                                 return test::distance(x, c) <= 8.0 &&
                                                        test::distance(x, c) > 5.0;
                                               })),
            0.9);
  cleanup.fill_holes = true;
  const Mask filled = segment_structure(ct, vessel_structure({}), cleanup, "ct");
  EXPECT_GE(test::dice(filled, test::truth_mask(scene.grid, test::sphere(c, 8.0))), 0.9);
  // Closing with a ball of 1 voxel must not grow a convex shape by more than its boundary shell:
  // the closed solid sphere stays within Dice 0.9 of the truth.
  cleanup.closing_radius_vox = 1;
  const Mask closed = segment_structure(ct, vessel_structure({}), cleanup, "ct");
  EXPECT_GE(test::dice(closed, test::truth_mask(scene.grid, test::sphere(c, 8.0))), 0.9);
}

TEST_F(SegmentTest, EmptySegmentationAndBadSeedsAreErrorsNamingTheStructure) {
  const Scene scene;
  const Volume ct = scene.ct();
  StructureSpec none = vessel_structure({});
  none.name = "portal_vein";
  none.lower = 5000.0;
  none.upper = 6000.0;
  try {
    segment_structure(ct, none, MaskCleanup{}, "ct.nii.gz");
    FAIL() << "an empty window must be an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.item(), "structure portal_vein");
    EXPECT_NE(e.problem().find("[5000, 6000]"), std::string::npos) << e.what();
    EXPECT_EQ(e.file(), "ct.nii.gz");
  }
  // A seed in the tissue, far from every vessel.
  EXPECT_THROW(segment_structure(ct, vessel_structure({{0.0, -20.0, 45.0}}), MaskCleanup{}, "ct"), Error);
  // A seed outside the image.
  EXPECT_THROW(segment_structure(ct, vessel_structure({{500.0, 0.0, 0.0}}), MaskCleanup{}, "ct"), Error);
  StructureSpec inverted = vessel_structure({});
  inverted.lower = 300.0;
  inverted.upper = 100.0;
  EXPECT_THROW(segment_structure(ct, inverted, MaskCleanup{}, "ct"), Error);
}

// Issue 16: a structure of one voxel gave a surface of 8 triangles around 1e-10 mm^3 and exit 0. A
// surface holding under a tenth of its mask's volume is refused, naming the input and the structure.
TEST_F(SegmentTest, AStructureTooSmallForASurfaceIsRefused) {
  const std::filesystem::path folder = std::filesystem::temp_directory_path() / "hepaflow_segment_speck";
  std::filesystem::remove_all(folder);
  std::filesystem::create_directories(folder);
  Volume ct;
  ct.geometry.size = {12, 12, 12};
  ct.voxels.assign(ct.geometry.n_voxels(), -100.0F);
  ct.voxels[ct.geometry.linear_idx(6, 6, 6)] = 200.0F;
  write_volume(folder / "speck.nrrd", ct);
  SegmentOptions options;
  options.input = {folder / "speck.nrrd"};
  options.output = folder / "out";
  options.qc = false;
  options.structures = {parse_structure_argument("v=150:400", false)};
  try {
    run_segment(options);
    ADD_FAILURE() << "a one-voxel structure was given a surface";
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), folder / "speck.nrrd");
    EXPECT_EQ(e.item(), "structure v");
    EXPECT_NE(e.problem().find("too small or thin for a surface"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(folder);
}

// Two spheres joined by a bridge one voxel thick: islanding from a seed in one keeps both; an opening of
// one voxel (before islanding) cuts the bridge, so only the seeded sphere is left.
TEST_F(SegmentTest, OpeningCutsAThinBridgeBeforeIslanding) {
  const ImageGeometry grid =
      test::centred_grid({45, 25, 25}, {0.8, 0.8, 0.8}, test::rotated_direction(0, 0), {0.0, 0.0, 0.0});
  const Vec3 a{-9.6, 0.0, 0.0};
  const Vec3 b{9.6, 0.0, 0.0};
  // The bridge's axis runs through a row of voxel centres (the grid is centred on the origin with an
  // odd number of voxels): a radius of 0.45 mm fills those 0.8 mm voxels and none of their neighbours.
  const test::Shape bridge = test::tube(a, b, 0.45);
  const Volume ct = test::render_ct(
      grid, kTissueHu,
      {{test::sphere(a, 5.0), kVesselHu}, {test::sphere(b, 5.0), kVesselHu}, {bridge, kVesselHu}}, 0.0);
  const Mask sphere_a = test::truth_mask(grid, test::sphere(a, 5.0));
  const Mask sphere_b = test::truth_mask(grid, test::sphere(b, 5.0));
  const Mask joined = segment_structure(ct, vessel_structure({a}), MaskCleanup{}, "ct");
  EXPECT_GT(overlap(joined, sphere_b), count_voxels(sphere_b) / 2) << "the bridge must join the spheres";
  MaskCleanup opened;
  opened.opening_radius_vox = 1;
  const Mask cut = segment_structure(ct, vessel_structure({a}), opened, "ct");
  EXPECT_EQ(overlap(cut, sphere_b), 0u);
  // An opening of one voxel rounds the sphere's boundary voxels only (Dice 0.9, as for thresholding).
  EXPECT_GE(test::dice(cut, sphere_a), 0.9);
}

// Distance statistics of the surface's vertices to a sphere.
struct SphereFit {
  double mean_abs_mm = 0.0;
  double max_abs_mm = 0.0;
};
SphereFit distance_to_sphere(const TriangleMesh& mesh, const Vec3& centre, double radius_mm) {
  SphereFit fit;
  for (const auto& v : mesh.vertices_mm) {
    const double d = std::abs(test::distance(v, centre) - radius_mm);
    fit.mean_abs_mm += d;
    fit.max_abs_mm = std::max(fit.max_abs_mm, d);
  }
  fit.mean_abs_mm /= static_cast<double>(mesh.vertices_mm.size());
  return fit;
}

void check_sphere_surface(bool mirrored) {
  const Vec3 centre{12.0, -18.0, 31.0};
  const double radius_mm = 9.0;
  const ImageGeometry grid =
      test::centred_grid({40, 36, 24}, {0.8, 0.9, 1.3}, test::rotated_direction(0.35, 0.5, mirrored), centre);
  const Mask mask = test::truth_mask(grid, test::sphere(centre, radius_mm));
  const TriangleMesh mesh = extract_surface(mask, SurfaceOptions{}, "sphere");
  const MeshTopology topology = mesh_topology(mesh);
  EXPECT_TRUE(topology.closed_manifold())
      << topology.n_boundary_edges << " boundary, " << topology.n_nonmanifold_edges << " non-manifold, "
      << topology.n_misoriented_edges << " misoriented edges";
  // Every edge is shared by exactly two triangles: 3F = 2E.
  EXPECT_EQ(3 * topology.n_triangles, 2 * topology.n_edges);
  EXPECT_EQ(topology.euler_characteristic, 2) << "a sphere is one closed genus-0 shell";

  // The voxelised sphere's boundary is known to within half a voxel along each axis; windowed-sinc
  // smoothing removes the staircase without shrinking. Mean |distance| < 0.3 of the mean voxel size
  // (1.0 mm) says the surface sits on the analytic sphere, not on the staircase (whose mean
  // deviation is about a quarter voxel); max < 1 voxel (1.3 mm) rules out local defects.
  const double mean_spacing_mm = (0.8 + 0.9 + 1.3) / 3.0;
  const SphereFit fit = distance_to_sphere(mesh, centre, radius_mm);
  std::printf("measured: sphere surface |distance| mean %.3f mm, max %.3f mm, volume %.1f mm^3\n",
              fit.mean_abs_mm, fit.max_abs_mm, enclosed_volume_mm3(mesh));
  EXPECT_LT(fit.mean_abs_mm, 0.3 * mean_spacing_mm);
  EXPECT_LT(fit.max_abs_mm, 1.3);
  // Outward normals: positive enclosed volume, within 3 % of 4/3 pi r^3 (the sinc filter preserves
  // volume; the voxelisation's own volume error for r = 9 mm voxels ~1 mm is about 1 %).
  const double volume_mm3 = 4.0 / 3.0 * std::numbers::pi * radius_mm * radius_mm * radius_mm;
  EXPECT_NEAR(enclosed_volume_mm3(mesh), volume_mm3, 0.03 * volume_mm3);
}

TEST_F(SegmentTest, SphereSurfaceIsClosedManifoldOnTheAnalyticSphere) { check_sphere_surface(false); }

TEST_F(SegmentTest, MirroredDirectionStillGivesOutwardNormals) { check_sphere_surface(true); }

// A continuous field's level set is contoured by linear interpolation along voxel edges: on the signed
// distance to a sphere (r = 9 mm, anisotropic 0.8-1.3 mm voxels, rotated axes) the vertices lie on the
// sphere to within the interpolation error of |x| along an edge, h²/(8r) = 0.023 mm for h = 1.3 mm;
// 0.05 mm bounds it. A staircase would be off by a quarter voxel. No voxel above the level, or a value
// that is not finite, is an error naming the item.
TEST_F(SegmentTest, IsosurfaceOfADistanceFieldLiesOnTheSphere) {
  const Vec3 centre{12.0, -18.0, 31.0};
  const double radius_mm = 9.0;
  const ImageGeometry grid =
      test::centred_grid({40, 36, 24}, {0.8, 0.9, 1.3}, test::rotated_direction(0.35, 0.5), centre);
  Volume field;
  field.geometry = grid;
  for (std::size_t k = 0; k < grid.size[2]; ++k) {
    for (std::size_t j = 0; j < grid.size[1]; ++j) {
      for (std::size_t i = 0; i < grid.size[0]; ++i) {
        const Vec3 x = grid.physical_from_index({double(i), double(j), double(k)});
        field.voxels.push_back(static_cast<float>(radius_mm - test::distance(x, centre)));
      }
    }
  }
  SurfaceOptions exact;
  exact.smoothing_iterations = 0;
  const TriangleMesh mesh = extract_isosurface(field, 0.0, exact, "distance field");
  const MeshTopology topology = mesh_topology(mesh);
  EXPECT_TRUE(topology.closed_manifold());
  EXPECT_EQ(topology.euler_characteristic, 2);
  const SphereFit fit = distance_to_sphere(mesh, centre, radius_mm);
  std::printf("measured: distance-field isosurface |distance| mean %.4f mm, max %.4f mm\n", fit.mean_abs_mm,
              fit.max_abs_mm);
  EXPECT_LT(fit.max_abs_mm, 0.05);
  EXPECT_GT(enclosed_volume_mm3(mesh), 0.0) << "normals point out";

  const auto expect_error = [&](const Volume& bad, const std::string& expected) {
    try {
      extract_isosurface(bad, 0.0, exact, "bad field");
      ADD_FAILURE() << "no error for " << expected;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("bad field"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  };
  Volume below = field;
  for (float& v : below.voxels) v = -1.0F;
  expect_error(below, "no voxel is above");
  Volume not_finite = field;
  not_finite.voxels[7] = std::numeric_limits<float>::quiet_NaN();
  expect_error(not_finite, "not a finite number");
}

TEST_F(SegmentTest, SurfaceOfMaskTouchingTheBorderIsClosed) {
  ImageGeometry grid;
  grid.size = {12, 12, 12};
  Mask mask;
  mask.geometry = grid;
  mask.voxels.assign(grid.n_voxels(), 1);  // fills the whole image: the padding must close it
  const TriangleMesh mesh = extract_surface(mask, SurfaceOptions{}, "cube");
  const MeshTopology topology = mesh_topology(mesh);
  EXPECT_TRUE(topology.closed_manifold());
  EXPECT_EQ(topology.euler_characteristic, 2);
}

TEST_F(SegmentTest, DecimatedSurfaceStaysClosed) {
  const Vec3 centre{0.0, 0.0, 0.0};
  const ImageGeometry grid =
      test::centred_grid({30, 30, 30}, {1.0, 1.0, 1.0}, test::rotated_direction(0, 0), centre);
  SurfaceOptions options;
  options.decimate_reduction = 0.5;
  const TriangleMesh full =
      extract_surface(test::truth_mask(grid, test::sphere(centre, 10.0)), SurfaceOptions{}, "s");
  const TriangleMesh mesh = extract_surface(test::truth_mask(grid, test::sphere(centre, 10.0)), options, "s");
  const MeshTopology topology = mesh_topology(mesh);
  EXPECT_TRUE(topology.closed_manifold());
  EXPECT_EQ(topology.euler_characteristic, 2);
  // Asked for half the triangles; decimation with preserved topology may stop a little short.
  EXPECT_LT(static_cast<double>(mesh.triangles.size()), 0.6 * static_cast<double>(full.triangles.size()));
}

// Windowed-sinc smoothing does not shrink a thin vessel: on a tube of radius 1.2 mm (3 voxels across,
// like the phantom's terminal arteries) the smoothed surface's mean distance to the axis equals that of
// the unsmoothed marching-cubes surface (which sits between inside and outside voxel centres, on
// average at the true radius) and the true radius, each within 0.1 voxel; Laplacian smoothing would
// pull every vertex toward the axis by a good part of a voxel.
TEST_F(SegmentTest, SmoothingDoesNotShrinkAThinVessel) {
  const ImageGeometry grid =
      test::centred_grid({40, 30, 30}, {0.8, 0.8, 0.8}, test::rotated_direction(0.3, 0.4), {0.0, 0.0, 0.0});
  const Vec3 a{-20.0, -3.0, 1.0};
  const Vec3 b{20.0, 3.0, -1.0};
  const double radius_mm = 1.2;
  const Mask mask = test::truth_mask(grid, test::tube(a, b, radius_mm));
  const auto mean_radius = [&](const TriangleMesh& mesh) {
    Vec3 axis{b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double length = test::distance(a, b);
    for (double& c : axis) c /= length;
    double sum = 0.0;
    std::size_t n = 0;
    for (const auto& v : mesh.vertices_mm) {
      const Vec3 d{v[0] - a[0], v[1] - a[1], v[2] - a[2]};
      const double t = d[0] * axis[0] + d[1] * axis[1] + d[2] * axis[2];
      if (t < 0.3 * length || t > 0.7 * length) continue;  // away from the ends and the grid's border
      const Vec3 foot{a[0] + t * axis[0], a[1] + t * axis[1], a[2] + t * axis[2]};
      sum += test::distance(v, foot);
      ++n;
    }
    return sum / static_cast<double>(n);
  };
  SurfaceOptions raw;
  raw.smoothing_iterations = 0;
  const double raw_mm = mean_radius(extract_surface(mask, raw, "tube"));
  const double smooth_mm = mean_radius(extract_surface(mask, SurfaceOptions{}, "tube"));
  std::printf(
      "measured: thin tube (r = %.2f mm) mean surface radius: marching cubes %.3f mm, smoothed %.3f mm\n",
      radius_mm, raw_mm, smooth_mm);
  EXPECT_NEAR(smooth_mm, raw_mm, 0.08);
  EXPECT_NEAR(smooth_mm, radius_mm, 0.08);
}

TEST_F(SegmentTest, TissuePointsAreVoxelCentres) {
  const Scene scene;
  const Mask mask = test::truth_mask(scene.grid, scene.sphere());
  const auto points = tissue_points(mask, 1);
  EXPECT_EQ(points.size(), count_voxels(mask));
  for (const auto& p : points) {
    // Voxel centres inside the analytic sphere (1e-9 mm: the same arithmetic as the truth).
    EXPECT_LE(test::distance(p, scene.sphere_centre), scene.sphere_radius_mm + 1e-9);
  }
  // Step 2 keeps about one voxel in eight (within 15 % for ~3000 voxels on a sphere).
  const auto sparse = tissue_points(mask, 2);
  EXPECT_NEAR(static_cast<double>(sparse.size()), points.size() / 8.0, 0.15 * points.size() / 8.0);

  const std::filesystem::path file = std::filesystem::temp_directory_path() / "hepaflow_test_tissue.ply";
  write_tissue_points_ply(file, points);
  auto reader = vtkSmartPointer<vtkPLYReader>::New();
  reader->SetFileName(file.c_str());
  reader->Update();
  vtkPolyData* read = reader->GetOutput();
  ASSERT_EQ(static_cast<std::size_t>(read->GetNumberOfPoints()), points.size());
  double p[3];
  read->GetPoint(10, p);
  // float32 storage: 1e-4 mm at coordinates of tens of mm.
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(p[a], points[10][a], 1e-4);
  std::filesystem::remove(file);
}

// The half-maximum boundary (segmentation/half_maximum.h) against closed forms: a tube twice as bright
// as the window was set for (window lower bound 150 HU = the half level of 200 HU on 100 HU; the tube
// is 300 HU), crossed by a 200 HU one it must leave alone. With partial volume alone, the window keeps
// voxels a third covered and more, so the bright tube comes out too thick; the half level keeps those
// half covered, i.e. (up to the wall's curvature) those whose centre is inside.
TEST_F(SegmentTest, HalfMaximumBoundaryFollowsEachVesselsOwnContrast) {
  const ImageGeometry grid =
      test::centred_grid({50, 50, 50}, {0.8, 0.8, 0.8}, test::rotated_direction(0.3, 0.2), {0.0, 0.0, 0.0});
  const test::Shape bright = test::tube({-25.0, 0.0, -3.0}, {25.0, 0.0, -3.0}, 3.0);
  const test::Shape normal = test::tube({0.0, -25.0, 4.0}, {0.0, 25.0, 4.0}, 2.0);
  const Volume ct = test::render_ct(grid, 100.0, {{bright, 300.0}, {normal, 200.0}}, 5.0);
  StructureSpec s;
  s.name = "vessels";
  s.lower = 150.0;
  s.upper = 1000.0;
  s.seeds_mm = {{0.0, 0.0, -3.0}, {0.0, 10.0, 4.0}};
  const Mask window = segment_structure(ct, s, MaskCleanup{}, "ct");
  s.half_maximum = true;
  const Mask half = segment_structure(ct, s, MaskCleanup{}, "ct");

  // Restricted to a slab around each tube away from the other (|y| > 8 for the bright one along x,
  // |x| > 8 for the other), compare mask volume with the truth's.
  const auto slab_volume = [&](const Mask& m, bool along_x) {
    std::size_t n = 0;
    for (std::size_t k = 0; k < grid.size[2]; ++k) {
      for (std::size_t j = 0; j < grid.size[1]; ++j) {
        for (std::size_t i = 0; i < grid.size[0]; ++i) {
          if (m.voxels[grid.linear_idx(i, j, k)] == 0) continue;
          const Vec3 x = grid.physical_from_index(
              {static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)});
          const bool in_slab = along_x ? (std::abs(x[0]) > 8.0 && std::abs(x[0]) < 18.0 && x[2] < 0.5)
                                       : (std::abs(x[1]) > 8.0 && std::abs(x[1]) < 18.0 && x[2] > 0.5);
          n += in_slab;
        }
      }
    }
    return static_cast<double>(n) * grid.voxel_volume_mm3();
  };
  // Two 10 mm stretches of each tube: 2 · 10 · π r².
  const double bright_mm3 = 20.0 * std::numbers::pi * 9.0;
  const double normal_mm3 = 20.0 * std::numbers::pi * 4.0;
  const double window_bright = slab_volume(window, true), half_bright = slab_volume(half, true);
  const double window_normal = slab_volume(window, false), half_normal = slab_volume(half, false);
  std::printf(
      "measured: bright tube volume / truth: window %.3f, half maximum %.3f; normal tube: %.3f, %.3f\n",
      window_bright / bright_mm3, half_bright / bright_mm3, window_normal / normal_mm3,
      half_normal / normal_mm3);
  // A wall a sixth of a voxel (0.13 mm) too far out adds 2 · 0.13 / 3 = 9 % to the bright tube: the
  // window must show it (> 5 %). The half level has no such bias, but the denoising it works on (a
  // Gaussian of SD s = 0.4 mm here) moves a curved wall of radius r inward by s^2 / (2 r): −s^2 / r^2 in
  // volume, −1.8 % on the bright tube and −4 % on the other. Tolerance 2.5 %: a 0.8 mm grid counts ~44
  // (~20) voxels per cross-section, and 5 HU of noise moves ~1 % of the boundary voxels.
  EXPECT_GT(window_bright / bright_mm3, 1.05);
  EXPECT_NEAR(half_bright / bright_mm3, 1.0 - 0.16 / 9.0, 0.025);
  EXPECT_NEAR(half_normal / normal_mm3, 1.0 - 0.16 / 4.0, 0.025);
  // The window was set for the other tube: its half level (6 %: ~20 voxels per cross-section).
  EXPECT_NEAR(window_normal / normal_mm3, 1.0, 0.06);

  // Label maps have no contrast to halve.
  StructureSpec label = parse_structure_argument("artery=3", true);
  label.half_maximum = true;
  EXPECT_THROW(check_structure(label, grid, "labels.nii.gz"), Error);
}

// Issue 14: the QC slices showed an empty slice for a small portal vein, crossing at the centre of the
// box of all the masks (the liver's). They now cross at the smallest structure's median voxel: an
// L-shaped vessel in one corner of a liver-sized mask, whose own box centre lies outside it too, is cut
// by each of the three slices, and so is the liver around it.
TEST_F(SegmentTest, QcSlicesCutTheSmallestStructure) {
  ImageGeometry grid;
  grid.size = {40, 40, 20};
  grid.spacing_mm = {0.8, 0.8, 2.5};
  grid.origin_mm = {-10.0, 5.0, 30.0};
  Mask liver, vessel;
  liver.geometry = vessel.geometry = grid;
  liver.voxels.assign(grid.n_voxels(), 1);
  vessel.voxels.assign(grid.n_voxels(), 0);
  for (std::size_t i = 2; i < 12; ++i) vessel.voxels[grid.linear_idx(i, 3, 17)] = 1;  // along i ...
  for (std::size_t k = 9; k < 18; ++k) vessel.voxels[grid.linear_idx(2, 3, k)] = 1;   // ... then along k
  const std::array<double, 3> crossing = qc_crossing_mm({{"liver", &liver}, {"vessel", &vessel}}, grid);
  const std::array<double, 3> index = grid.index_from_physical(crossing);
  std::array<std::size_t, 3> slice{};
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(index[a], std::round(index[a]), 1e-9) << "axis " << a << ": a voxel's slice";
    slice[a] = static_cast<std::size_t>(std::lround(index[a]));
  }
  // Each slice (i, j or k fixed) holds vessel voxels.
  for (int a = 0; a < 3; ++a) {
    std::size_t n_cut = 0;
    for (std::size_t k = 0; k < grid.size[2]; ++k)
      for (std::size_t j = 0; j < grid.size[1]; ++j)
        for (std::size_t i = 0; i < grid.size[0]; ++i) {
          const std::array<std::size_t, 3> ijk{i, j, k};
          n_cut += ijk[a] == slice[a] && vessel.voxels[grid.linear_idx(i, j, k)] != 0;
        }
    EXPECT_GT(n_cut, 0U) << "the slice across axis " << a << " misses the vessel";
  }
  // With no voxel in any mask, the volume's centre.
  Mask empty = vessel;
  empty.voxels.assign(grid.n_voxels(), 0);
  const std::array<double, 3> centre = qc_crossing_mm({{"empty", &empty}}, grid);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(centre[a], volume_centre_mm(grid)[a], 1e-9);
}

TEST_F(SegmentTest, StructureArgumentSyntax) {
  const StructureSpec pv = parse_structure_argument("portal_vein=28.05:255@1.5,-2,3@4,5,-6e1", false);
  EXPECT_EQ(pv.name, "portal_vein");
  EXPECT_DOUBLE_EQ(pv.lower, 28.05);
  EXPECT_DOUBLE_EQ(pv.upper, 255.0);
  ASSERT_EQ(pv.seeds_mm.size(), 2u);
  EXPECT_DOUBLE_EQ(pv.seeds_mm[1][2], -60.0);
  const StructureSpec liver = parse_structure_argument("liver=64:inf", false);
  EXPECT_TRUE(std::isinf(liver.upper));
  EXPECT_TRUE(liver.seeds_mm.empty());
  const StructureSpec label = parse_structure_argument("artery=3@0,0,0", true);
  EXPECT_TRUE(label.from_label_map);
  EXPECT_EQ(label.lower, 3.0);
  for (const char* bad : {"pv", "=1:2", "pv=1", "pv=a:2", "pv=1:2@1,2", "pv=1:2@1,2,x", "pv=1:2:3"}) {
    EXPECT_THROW(parse_structure_argument(bad, false), Error) << bad;
  }
  EXPECT_THROW(parse_structure_argument("pv=2.5", true), Error);

  std::vector<StructureSpec> structures = {pv};
  parse_roi_argument("portal_vein=-1,-2,-3:4,5,6", structures);
  ASSERT_TRUE(structures[0].roi.has_value());
  EXPECT_EQ(structures[0].roi->max_mm[2], 6.0);
  parse_cut_argument("portal_vein=0,0,10:0,0,-1", structures);
  ASSERT_EQ(structures[0].cut_planes.size(), 1u);
  EXPECT_EQ(structures[0].cut_planes[0].normal[2], -1.0);
  EXPECT_THROW(parse_cut_argument("liver=0,0,10:0,0,-1", structures), Error);
  EXPECT_FALSE(structures[0].half_maximum);
  parse_half_maximum_argument("portal_vein", structures);
  EXPECT_TRUE(structures[0].half_maximum);
  EXPECT_THROW(parse_half_maximum_argument("liver", structures), Error);
}

TEST_F(SegmentTest, CaseFileSection) {
  const std::filesystem::path file =
      std::filesystem::temp_directory_path() / "hepaflow_test_segment_case.toml";
  {
    std::ofstream out(file);
    out << "[segment]\ninput = \"ct.nii.gz\"\noutput = \"seg\"\ntissue = \"liver\"\nfill_holes = false\n"
        << "[[segment.structures]]\nname = \"portal_vein\"\nwindow = [28.05, 255]\nseeds = [[1, 2, 3], [4, "
           "5, 6]]\n"
        << "cut_planes = [{ point_mm = [0, 0, 0], normal = [0, 0, 1] }]\nhalf_maximum = true\n"
        << "[[segment.structures]]\nname = \"liver\"\nwindow = [64, 255]\nroi_min_mm = [-1, -1, -1]\n"
        << "roi_max_mm = [1, 1, 1]\n";
  }
  const toml::value root = parse_toml_file(file);
  SegmentOptions options;
  read_segment_options(toml_section(root.as_table(), "segment", file), options, file, "segment",
                       file.parent_path());
  EXPECT_EQ(options.input, std::vector<std::filesystem::path>{file.parent_path() / "ct.nii.gz"});
  EXPECT_FALSE(options.cleanup.fill_holes);
  ASSERT_EQ(options.structures.size(), 2u);
  EXPECT_EQ(options.structures[0].seeds_mm.size(), 2u);
  EXPECT_EQ(options.structures[0].cut_planes.size(), 1u);
  EXPECT_TRUE(options.structures[1].roi.has_value());
  EXPECT_TRUE(options.structures[0].half_maximum);
  EXPECT_FALSE(options.structures[1].half_maximum);
  EXPECT_NO_THROW(options.check());
  const nlohmann::json json = segment_options_json(options);
  EXPECT_EQ(json["structures"][0]["name"], "portal_vein");
  EXPECT_EQ(json["structures"][0]["half_maximum"], true);

  // An unknown key inside a structure table names it.
  {
    std::ofstream out(file);
    out << "[segment]\n[[segment.structures]]\nname = \"pv\"\nwindow = [1, 2]\nseed = [[1, 2, 3]]\n";
  }
  const toml::value bad = parse_toml_file(file);
  SegmentOptions bad_options;
  try {
    read_segment_options(toml_section(bad.as_table(), "segment", file), bad_options, file, "segment",
                         file.parent_path());
    FAIL() << "unknown key accepted";
  } catch (const Error& e) {
    EXPECT_NE(e.item().find("seed"), std::string::npos) << e.what();
  }
  std::filesystem::remove(file);
}

TEST_F(SegmentTest, DriverWritesMasksSurfacesTissueAndQc) {
  const Scene scene;
  const std::filesystem::path folder =
      std::filesystem::temp_directory_path() / "hepaflow_test_segment_driver";
  std::filesystem::remove_all(folder);
  write_volume(folder / "ct.nii.gz", scene.ct());
  SegmentOptions options;
  options.input = {folder / "ct.nii.gz"};
  options.output = folder / "out";
  options.tissue = "sphere";
  StructureSpec sphere = vessel_structure({scene.sphere_centre});
  sphere.name = "sphere";
  StructureSpec tube = vessel_structure({scene.tube_a});
  tube.name = "tube";
  options.structures = {sphere, tube};
  const SegmentReport report = run_segment(options);
  for (const auto& file : segment_outputs(options)) EXPECT_TRUE(std::filesystem::exists(file)) << file;
  EXPECT_EQ(report.outputs.size(), segment_outputs(options).size());
  ASSERT_EQ(report.structures.size(), 2u);
  for (const StructureReport& s : report.structures) {
    EXPECT_EQ(s.euler_characteristic, 2) << s.name;
    // The surface encloses the mask's volume to within its boundary shell (10 %: the tube is only
    // ~5 voxels across, where half a voxel of boundary is a large share).
    EXPECT_NEAR(s.surface_volume_mm3, s.mask_volume_mm3, 0.1 * s.mask_volume_mm3) << s.name;
  }
  // The mask written as NIfTI reads back onto the CT's grid with the same voxels as the truth-level Dice.
  const LabelMap mask = read_label_map(options.output / "sphere.mask.nii.gz");
  EXPECT_TRUE(same_grid(mask.geometry, scene.grid));
  Mask as_mask;
  as_mask.geometry = mask.geometry;
  as_mask.voxels.assign(mask.voxels.begin(), mask.voxels.end());
  EXPECT_GE(test::dice(as_mask, test::truth_mask(scene.grid, scene.sphere())), 0.9);

  // The QC picture through the sphere's seed shows its mask in the first overlay colour (BGR 60, 60,
  // 255 over grey): the red pixels cover the sphere's cross-section, pi 8^2 mm^2 (the slice passes within
  // half a voxel of the centre), at the picture's square pixels of max(64 * 0.8, 60 * 0.9) / 512 mm.
  // 10 %: the mask's own boundary error (Dice >= 0.9) on ~250 voxels of the cross-section.
  const cv::Mat picture = cv::imread((options.output / "qc" / "sphere_axial.png").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(picture.empty());
  std::size_t n_red = 0;
  for (int r = 0; r < picture.rows; ++r) {
    for (int c = 0; c < picture.cols; ++c) {
      const cv::Vec3b p = picture.at<cv::Vec3b>(r, c);
      n_red += p[2] > p[1] + 50 && p[2] > p[0] + 50;
    }
  }
  const double mm_per_pixel = 60 * 0.9 / 512.0;
  const double red_mm2 = static_cast<double>(n_red) * mm_per_pixel * mm_per_pixel;
  std::printf("measured: QC axial picture %dx%d, sphere overlay %.1f mm^2 (cross-section %.1f mm^2)\n",
              picture.cols, picture.rows, red_mm2, std::numbers::pi * 64.0);
  EXPECT_NEAR(red_mm2, std::numbers::pi * 64.0, 0.1 * std::numbers::pi * 64.0);
  std::filesystem::remove_all(folder);
}

TEST_F(SegmentTest, CommandLineRunsTheStageAndWritesAManifest) {
  const Scene scene;
  const std::filesystem::path folder =
      std::filesystem::temp_directory_path() / "hepaflow_test_segment_command";
  std::filesystem::remove_all(folder);
  write_volume(folder / "ct.nrrd", scene.ct());
  // A case file provides the structure; the command line overrides its output folder.
  {
    std::ofstream out(folder / "case.toml");
    out << "[segment]\ninput = \"ct.nrrd\"\noutput = \"from_case\"\nqc = false\n"
        << "[[segment.structures]]\nname = \"sphere\"\nwindow = [100, 1000]\nseeds = [["
        << scene.sphere_centre[0] << ", " << scene.sphere_centre[1] << ", " << scene.sphere_centre[2]
        << "]]\n";
  }
  CLI::App app;
  setup_segment_command(app);
  const std::string output = (folder / "out").string();
  const std::string case_file = (folder / "case.toml").string();
  std::vector<std::string> args = {"--case", case_file, "--output", output, "--fill-holes=false"};
  std::reverse(args.begin(), args.end());  // CLI11 takes the arguments last-first
  app.parse(args);
  EXPECT_TRUE(std::filesystem::exists(folder / "out" / "sphere.stl"));
  EXPECT_FALSE(std::filesystem::exists(folder / "from_case"));
  EXPECT_FALSE(std::filesystem::exists(folder / "out" / "qc")) << "qc = false from the case file";
  const nlohmann::json manifest = nlohmann::json::parse(read_text_file(folder / "out" / "manifest.json"));
  EXPECT_NE(manifest.dump().find("sphere.mask.nii.gz"), std::string::npos);

  // --structure on the command line, several seeds, with an ROI; an empty window fails naming it.
  CLI::App again;
  setup_segment_command(again);
  const std::string input = (folder / "ct.nrrd").string();
  std::vector<std::string> bad = {"--input", input,         "--output",
                                  output,    "--structure", "portal_vein=3000:4000"};
  std::reverse(bad.begin(), bad.end());
  try {
    again.parse(bad);
    FAIL() << "empty segmentation accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.item(), "structure portal_vein");
    EXPECT_NE(e.problem().find("[3000, 4000] HU"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(folder);
}

TEST_F(SegmentTest, LabelMapStructures) {
  const Scene scene;
  LabelMap labels;
  labels.geometry = scene.grid;
  labels.voxels.assign(scene.grid.n_voxels(), 0);
  const Mask sphere = test::truth_mask(scene.grid, scene.sphere());
  const Mask tube = test::truth_mask(scene.grid, scene.tube());
  for (std::size_t idx = 0; idx < labels.voxels.size(); ++idx) {
    if (sphere.voxels[idx] != 0) labels.voxels[idx] = 4;
    if (tube.voxels[idx] != 0) labels.voxels[idx] = 7;
  }
  StructureSpec s = parse_structure_argument("tube=7", true);
  const Mask mask = segment_structure(labels, s, MaskCleanup{}, "labels.nii.gz");
  // Label selection is exact (hole filling changes nothing in a solid tube).
  EXPECT_EQ(test::dice(mask, tube), 1.0);
  s.lower = s.upper = 9;
  EXPECT_THROW(segment_structure(labels, s, MaskCleanup{}, "labels.nii.gz"), Error);

  // The same from the command line: a label map file and --labels NAME=VALUE.
  const std::filesystem::path folder =
      std::filesystem::temp_directory_path() / "hepaflow_test_segment_labels";
  std::filesystem::remove_all(folder);
  Volume as_file;
  as_file.geometry = labels.geometry;
  as_file.voxels.assign(labels.voxels.begin(), labels.voxels.end());
  write_volume(folder / "labels.nii.gz", as_file);
  CLI::App app;
  setup_segment_command(app);
  std::vector<std::string> args = {"--input",   (folder / "labels.nii.gz").string(),
                                   "--output",  (folder / "out").string(),
                                   "--labels",  "tube=7",
                                   "--labels",  "sphere=4",
                                   "--qc=false"};
  std::reverse(args.begin(), args.end());  // CLI11 takes the arguments last-first
  app.parse(args);
  for (const auto& [name, truth] : {std::pair{"tube", &tube}, std::pair{"sphere", &sphere}}) {
    const LabelMap read = read_label_map(folder / "out" / (std::string(name) + ".mask.nii.gz"));
    Mask read_mask;
    read_mask.geometry = read.geometry;
    read_mask.voxels.assign(read.voxels.begin(), read.voxels.end());
    EXPECT_EQ(test::dice(read_mask, *truth), 1.0) << name;
  }
  std::filesystem::remove_all(folder);
}

// A bad value names its option by the declared key: a flag on the command line, `segment.key` in a
// case file.
TEST(SegmentOptions, BadValuesNameTheOption) {
  SegmentOptions options;
  options.input = {"ct.nii.gz"};
  options.output = "out";
  options.structures.push_back(parse_structure_argument("liver=64:255", false));
  const auto error_of = [&options]() -> OptionError {
    try {
      options.check();
    } catch (const OptionError& e) {
      return e;
    }
    return OptionError("", "accepted");
  };
  options.tissue_step = 0;
  EXPECT_EQ(error_of().key(), "tissue_step");
  EXPECT_STREQ(error_of().as_flags().what(), "--tissue-step: must be at least 1");
  EXPECT_STREQ(error_of().in_file("case.toml", "segment").what(),
               "case.toml: segment.tissue_step: must be at least 1");
  options.tissue_step = 1;
  options.qc_window_lo = 300.0;
  EXPECT_STREQ(error_of().as_flags().what(), "--qc-window-lo: must be below --qc-window-hi");
  options.qc_window_lo = -160.0;
  options.cleanup.opening_radius_vox = 30;
  EXPECT_STREQ(error_of().as_flags().what(), "--opening-radius-vox: must be in 0..20");
  options.cleanup.opening_radius_vox = 0;
  options.surface.smoothing_passband = 0.0;
  EXPECT_STREQ(error_of().as_flags().what(), "--smoothing-passband: must be in (0, 2]");
  options.surface.smoothing_passband = 0.1;
  options.tissue = "spleen";
  EXPECT_STREQ(error_of().as_flags().what(),
               "--tissue: names structure 'spleen', which is not among the structures");
  options.tissue.clear();
  options.input.clear();
  EXPECT_STREQ(error_of().as_flags().what(), "--input: is required");
}

}  // namespace
}  // namespace hepaflow
