// Centerlines of analytic vessel surfaces against their known axes and radii.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <numbers>
#include <string>

#include "centerlines/centerlines.h"
#include "centerlines/endpoints.h"
#include "centerlines/paths.h"
#include "pipeline/atomic_file.h"
#include "pipeline/error.h"
#include "pipeline/progress.h"
#include "test_meshes.h"

namespace hepaflow {
namespace {

using test::Vec3;

// What the truth says about a point of a computed centerline.
struct Truth {
  double distance_to_axis_mm;  // distance to the nearest point of the true axis
  double radius_mm;            // true maximum inscribed sphere radius there
  bool excluded;               // near an end or a junction, where the comparison does not apply
};

struct Errors {
  double max_offset_over_radius = 0.0;  // max distance to the axis / true radius
  double max_radius_error = 0.0;        // max |R − R_true| / R_true
  std::size_t n_compared = 0;
};

Errors compare(const CenterlineResult& result, const std::function<Truth(const Vec3&)>& truth) {
  Errors errors;
  for (const Centerline& c : result.centerlines) {
    for (std::size_t i = 0; i < c.line.size(); ++i) {
      const Truth t = truth(c.line.points_mm[i]);
      if (t.excluded) continue;
      ++errors.n_compared;
      errors.max_offset_over_radius =
          std::max(errors.max_offset_over_radius, t.distance_to_axis_mm / t.radius_mm);
      errors.max_radius_error =
          std::max(errors.max_radius_error, std::abs(c.line.radius_mm[i] - t.radius_mm) / t.radius_mm);
    }
  }
  // The measured errors, for the record (the tolerances are asserted by each test).
  std::printf("    %zu points compared: max offset %.4f radii, max radius error %.4f\n", errors.n_compared,
              errors.max_offset_over_radius, errors.max_radius_error);
  return errors;
}

// Every segment of every centerline, sampled at tenths, lies inside (sdf < 0).
void expect_inside(const CenterlineResult& result, const std::function<double(const Vec3&)>& sdf) {
  for (const Centerline& c : result.centerlines) {
    for (std::size_t i = 1; i < c.line.size(); ++i) {
      for (int k = 0; k <= 10; ++k) {
        const double w = k / 10.0;
        const Vec3& a = c.line.points_mm[i - 1];
        const Vec3& b = c.line.points_mm[i];
        const Vec3 p{a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1]), a[2] + w * (b[2] - a[2])};
        // The centres of open ends lie on the cut plane, where the tube's sdf is 0 up to rounding.
        ASSERT_LT(sdf(p), 1e-9) << "centerline " << c.outlet_idx << " leaves the vessel at point " << i;
      }
    }
  }
}

class CenterlinesTest : public ::testing::Test {
 protected:
  void SetUp() override { Progress::set_quiet(true); }
};

// The specification: the centerline within 5% of the radius from the true axis and the radius
// within 5%, away from the ends.
constexpr double kAxisTolerance = 0.05;
constexpr double kRadiusTolerance = 0.05;

// A straight open tube of radius 2 mm and length 30 mm along z, 64 vertices around.
TEST_F(CenterlinesTest, StraightOpenTube) {
  const double radius_mm = 2.0;
  const double length_mm = 30.0;
  test::TubeSpec spec;
  spec.axis = [&](double t) { return Vec3{0.0, 0.0, t * length_mm}; };
  spec.radius = [&](double) { return radius_mm; };
  spec.n_rings = 150;
  const CenterlineResult result = compute_centerlines(test::make_tube(spec), CenterlineOptions{});
  ASSERT_EQ(result.n_open_ends, 2u);
  ASSERT_EQ(result.centerlines.size(), 1u);
  // Both ends are openings of equal size; the line runs from one opening's centre to the other's.
  const Polyline& line = result.centerlines[0].line;
  std::printf("measured: the line runs from z = %.3f to %.3f mm (radii %.3f and %.3f mm there)\n",
              result.inlet_mm[2], result.outlets_mm[0][2], line.radius_mm.front(), line.radius_mm.back());
  const double start_z = line.points_mm.front()[2];
  const double end_z = line.points_mm.back()[2];
  EXPECT_NEAR(std::min(start_z, end_z), 0.0, 1e-9);  // the loop centroid is exact on a ring
  EXPECT_NEAR(std::max(start_z, end_z), length_mm, 1e-9);
  // Within one radius of an opening, the inscribed spheres are cut by the cap VMTK-style capping
  // adds, so the Voronoi vertices there lie off the axis: excluded.
  const Errors errors = compare(result, [&](const Vec3& p) {
    const double r_true = radius_mm * std::cos(std::numbers::pi / 64);  // the polygon's inradius
    return Truth{std::hypot(p[0], p[1]), r_true, p[2] < radius_mm || p[2] > length_mm - radius_mm};
  });
  EXPECT_GT(errors.n_compared, 40u);
  EXPECT_LT(errors.max_offset_over_radius, kAxisTolerance);
  EXPECT_LT(errors.max_radius_error, kRadiusTolerance);
  // Arc length: the line is the axis, so its length is the tube's (up to the removed zig-zag).
  EXPECT_NEAR(line.length_mm(), length_mm, 0.01 * length_mm);
  expect_inside(result, [&](const Vec3& p) {
    return std::max(
        {std::hypot(p[0], p[1]) - radius_mm * std::cos(std::numbers::pi / 64), -p[2], p[2] - length_mm});
  });
}

// A half torus: axis a circle of radius 12 mm, tube radius 2 mm, open ends. The maximum inscribed
// sphere of a torus is its tube radius (the axis circle is its medial axis, since 2 < 12).
TEST_F(CenterlinesTest, CurvedOpenTube) {
  const double bend_mm = 12.0;
  const double radius_mm = 2.0;
  test::TubeSpec spec;
  spec.axis = [&](double t) {
    return Vec3{bend_mm * std::cos(std::numbers::pi * t), bend_mm * std::sin(std::numbers::pi * t), 0.0};
  };
  spec.radius = [&](double) { return radius_mm; };
  spec.n_rings = 200;
  const CenterlineResult result = compute_centerlines(test::make_tube(spec), CenterlineOptions{});
  ASSERT_EQ(result.n_open_ends, 2u);
  ASSERT_EQ(result.centerlines.size(), 1u);
  // Excluded: within one radius (of arc) from either opening, as for the straight tube.
  const Errors errors = compare(result, [&](const Vec3& p) {
    const double angle = std::atan2(p[1], p[0]);
    const bool near_end = bend_mm * angle < radius_mm || bend_mm * (std::numbers::pi - angle) < radius_mm;
    return Truth{std::hypot(std::hypot(p[0], p[1]) - bend_mm, p[2]), radius_mm, near_end};
  });
  EXPECT_GT(errors.n_compared, 50u);
  EXPECT_LT(errors.max_offset_over_radius, kAxisTolerance);
  EXPECT_LT(errors.max_radius_error, kRadiusTolerance);
  // The axis is π·12 mm long; the centerline is that arc (smoothing shortens it by under 0.1%).
  EXPECT_NEAR(result.centerlines[0].line.length_mm(), std::numbers::pi * bend_mm,
              0.01 * std::numbers::pi * bend_mm);
}

// A closed (capped) cone frustum: radius 3 mm at z = 0 to 1.5 mm at z = 30 mm, flat discs at both
// ends. The discs are flat caps, taken as openings (centerlines/flat_caps.h): the line runs from the
// wider disc's centre to the other's.
TEST_F(CenterlinesTest, TaperedCappedTube) {
  const double length_mm = 30.0;
  const auto radius_at = [&](double z) { return 3.0 - 1.5 * z / length_mm; };
  test::TubeSpec spec;
  spec.axis = [&](double t) { return Vec3{0.0, 0.0, t * length_mm}; };
  spec.radius = [&](double t) { return radius_at(t * length_mm); };
  spec.n_rings = 160;
  spec.caps = true;
  const CenterlineResult result = compute_centerlines(test::make_tube(spec), CenterlineOptions{});
  ASSERT_EQ(result.n_flat_caps, 2u);
  ASSERT_EQ(result.n_open_ends, 2u);
  ASSERT_EQ(result.centerlines.size(), 1u) << "one true outlet and no spurious one";
  const Polyline& line = result.centerlines[0].line;
  std::printf("measured: the line runs from z = %.3f to %.3f mm (radii %.3f and %.3f mm there)\n",
              result.inlet_mm[2], result.outlets_mm[0][2], line.radius_mm.front(), line.radius_mm.back());
  // The discs' centres are the centroids of their rims, which are regular polygons on the axis.
  EXPECT_NEAR(result.inlet_mm[2], 0.0, 1e-6);
  EXPECT_NEAR(result.outlets_mm[0][2], length_mm, 1e-6);
  EXPECT_NEAR(std::hypot(result.inlet_mm[0], result.inlet_mm[1]), 0.0, 1e-6);
  // The sphere centred on the axis of a cone of half-angle α touches the wall at R = r(z)·cos α.
  const double cos_alpha = std::cos(std::atan(1.5 / length_mm));
  // Excluded: within two radii of the discs, where the spheres touch the disc (R < r) and the line
  // ends.
  const Errors errors = compare(result, [&](const Vec3& p) {
    const double r = radius_at(p[2]);
    return Truth{std::hypot(p[0], p[1]), r * cos_alpha, p[2] < 2.0 * r || p[2] > length_mm - 2.0 * r};
  });
  EXPECT_GT(errors.n_compared, 30u);
  EXPECT_LT(errors.max_offset_over_radius, kAxisTolerance);
  EXPECT_LT(errors.max_radius_error, kRadiusTolerance);
}

double capsule_sdf(const Vec3& p, const Vec3& a, const Vec3& b, double radius_mm) {
  return test::distance_to_segment(p, a, b) - radius_mm;
}

// A Y bifurcation: a parent capsule of radius 2 mm from (0,0,0) to the junction (0,0,15) and two
// daughters of radius 1.5 mm to (±7,0,27), meshed by marching cubes (closed, like segment's output).
TEST_F(CenterlinesTest, YBifurcationMarchingCubes) {
  const Vec3 root{0, 0, 0};
  const Vec3 junction{0, 0, 15};
  const Vec3 left{-7, 0, 27};
  const Vec3 right{7, 0, 27};
  const double parent_mm = 2.0;
  const double daughter_mm = 1.5;
  const auto sdf = [&](const Vec3& p) {
    return std::min({capsule_sdf(p, root, junction, parent_mm), capsule_sdf(p, junction, left, daughter_mm),
                     capsule_sdf(p, junction, right, daughter_mm)});
  };
  const TriangleMesh mesh = test::make_implicit_surface(sdf, {-10, -3, -3}, {10, 3, 30}, 0.15);
  const CenterlineResult result = compute_centerlines(mesh, CenterlineOptions{});
  ASSERT_EQ(result.centerlines.size(), 2u) << "two true outlets and no spurious one";
  // The lines run to the centres of the rounded ends (the capsules' end points): closed_end stops
  // them at most (1 - closed_end_radius_fraction) = 0.1 radii past the centre; the marching-cubes
  // grid (0.15 mm, 0.1 of the daughter's radius) and the smoothing add about as much again.
  const double end_tolerance_radii = 0.25;
  std::printf("measured: inlet %.3f radii from the root's end centre\n",
              test::distance(result.inlet_mm, root) / parent_mm);
  EXPECT_LT(test::distance(result.inlet_mm, root), end_tolerance_radii * parent_mm);
  // Each true outlet is the end of exactly one centerline.
  for (const Vec3& outlet : {left, right}) {
    int n_found = 0;
    double nearest_mm = std::numeric_limits<double>::infinity();
    for (const Vec3& end : result.outlets_mm) {
      nearest_mm = std::min(nearest_mm, test::distance(end, outlet));
      n_found += test::distance(end, outlet) < end_tolerance_radii * daughter_mm ? 1 : 0;
    }
    std::printf("measured: a line ends %.3f radii from the end centre at x = %g\n", nearest_mm / daughter_mm,
                outlet[0]);
    EXPECT_EQ(n_found, 1) << "outlet at x = " << outlet[0];
  }
  // Excluded: within two radii of the rounded ends (where the spheres shrink) and within two parent radii of
  // the junction, where the largest sphere grows to fill the fork and the line turns.
  const Errors errors = compare(result, [&](const Vec3& p) {
    const double to_parent = test::distance_to_segment(p, root, junction);
    const double to_left = test::distance_to_segment(p, junction, left);
    const double to_right = test::distance_to_segment(p, junction, right);
    const bool near_end = test::distance(p, root) < 2.0 * parent_mm ||
                          test::distance(p, left) < 2.0 * daughter_mm ||
                          test::distance(p, right) < 2.0 * daughter_mm;
    const bool near_junction = test::distance(p, junction) < 2.0 * parent_mm;
    if (to_parent <= std::min(to_left, to_right))
      return Truth{to_parent, parent_mm, near_end || near_junction};
    return Truth{std::min(to_left, to_right), daughter_mm, near_end || near_junction};
  });
  EXPECT_GT(errors.n_compared, 50u);
  EXPECT_LT(errors.max_offset_over_radius, kAxisTolerance);
  EXPECT_LT(errors.max_radius_error, kRadiusTolerance);
  expect_inside(result, sdf);
}

// Issue 16: a closed surface whose vertices lie in one plane was refused by CGAL's Delaunay ("the
// surface vertices are coplanar"), naming no file. It is refused as flat, naming the surface.
TEST_F(CenterlinesTest, AFlatClosedSurfaceIsRefusedNamingTheFile) {
  TriangleMesh fin;
  fin.vertices_mm = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {3, 3, 0}};
  fin.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {2, 0, 3}};
  try {
    compute_centerlines(fin, CenterlineOptions{}, "fin.stl");
    FAIL() << "a flat surface was taken";
  } catch (const Error& error) {
    EXPECT_EQ(error.file(), std::filesystem::path("fin.stl"));
    EXPECT_NE(error.problem().find("encloses no volume"), std::string::npos) << error.what();
  }
}

// Issue 14/16: an --inlet seed is snapped to the nearest end. Three radii off that end it is taken,
// with a warning naming the distance; a metre away (another frame or case) it belongs to no end of the
// surface and is refused, naming the file, the seed and the distance.
TEST_F(CenterlinesTest, AnInletSeedFarFromEveryEndIsAWarningOrARefusal) {
  const Vec3 root{0, 0, 0};
  const Vec3 junction{0, 0, 15};
  const Vec3 left{-7, 0, 27};
  const Vec3 right{7, 0, 27};
  const auto sdf = [&](const Vec3& p) {
    return std::min({capsule_sdf(p, root, junction, 2.0), capsule_sdf(p, junction, left, 1.5),
                     capsule_sdf(p, junction, right, 1.5)});
  };
  const TriangleMesh mesh = test::make_implicit_surface(sdf, {-10, -3, -3}, {10, 3, 30}, 0.3);
  CenterlineOptions options;
  options.inlet = {0.0, 0.0, -6.0};  // three root radii below the root's end
  const CenterlineResult near = compute_centerlines(mesh, options, "y.stl");
  EXPECT_LT(test::distance(near.inlet_mm, root), 1.0);
  ASSERT_EQ(near.warnings.size(), 1U);
  EXPECT_NE(near.warnings.front().find("from the nearest end"), std::string::npos) << near.warnings.front();

  options.inlet = {1000.0, 0.0, 0.0};
  try {
    compute_centerlines(mesh, options, "y.stl");
    FAIL() << "a seed a metre away was taken";
  } catch (const Error& error) {
    EXPECT_EQ(error.file(), std::filesystem::path("y.stl"));
    EXPECT_NE(error.item().find("--inlet"), std::string::npos) << error.what();
    EXPECT_NE(error.problem().find("another frame"), std::string::npos) << error.what();
  }

  // So is an --outlets point a metre away; the fault is the outlets file's, not the surface's (which
  // the message named before, saying the outlet "cannot be reached from the inlet").
  options.inlet.clear();
  options.outlets =
      std::filesystem::temp_directory_path() / ("far_outlets_" + std::to_string(::getpid()) + ".csv");
  write_text_atomically(options.outlets, "x_mm,y_mm,z_mm\n-7,0,27\n1e6,0,0\n");
  try {
    compute_centerlines(mesh, options, "y.stl");
    FAIL() << "an outlet a kilometre away was taken";
  } catch (const Error& error) {
    EXPECT_EQ(error.file(), options.outlets);
    EXPECT_NE(error.item().find("outlet 1"), std::string::npos) << error.what();
    EXPECT_NE(error.problem().find("another frame"), std::string::npos) << error.what();
  }
  std::filesystem::remove(options.outlets);
}

// Two legs of a hairpin 0.6 mm apart (radius 2 mm, axes 4.6 mm apart): the Delaunay tetrahedra span
// the gap, but the centerline from one leg to the other must go round the bend.
TEST_F(CenterlinesTest, TouchingVesselsPathGoesRoundTheBend) {
  const double radius_mm = 2.0;
  const double half_mm = radius_mm + 0.3;
  const Vec3 left_bottom{-half_mm, 0, 0};
  const Vec3 left_top{-half_mm, 0, 20};
  const Vec3 right_bottom{half_mm, 0, 0};
  const Vec3 right_top{half_mm, 0, 20};
  const auto bend_sdf = [&](const Vec3& p) {
    if (p[2] < 20.0) return 1e9;
    return std::hypot(std::hypot(p[0], p[2] - 20.0) - half_mm, p[1]) - radius_mm;
  };
  const auto sdf = [&](const Vec3& p) {
    return std::min({capsule_sdf(p, left_bottom, left_top, radius_mm),
                     capsule_sdf(p, right_bottom, right_top, radius_mm), bend_sdf(p)});
  };
  const TriangleMesh mesh = test::make_implicit_surface(sdf, {-5, -2.5, -2.5}, {5, 2.5, 25}, 0.12);
  CenterlineOptions options;
  options.inlet = {-half_mm, 0.0, -radius_mm};
  const CenterlineResult result = compute_centerlines(mesh, options);
  ASSERT_EQ(result.centerlines.size(), 1u);
  expect_inside(result, sdf);
  // Round the bend the axis is 2·20 + π·2.3 mm long; the ends are trimmed by at most ~1.5 radii
  // plus the 2 mm of rounded cap each, so the line is at least 2·20 + π·2.3 − 2·(2 + 1.5·2) mm.
  EXPECT_GT(result.centerlines[0].line.length_mm(), 2 * 20.0 + std::numbers::pi * half_mm - 2 * (2.0 + 3.0));
}

// The search itself: a square a–b–c–d with the diagonal a–c short but outside. The path must take
// the long way, which only the wall check can tell.
TEST_F(CenterlinesTest, MinimalPathAvoidsEdgesThatLeaveTheSurface) {
  VoronoiGraph graph;
  graph.positions_mm = {{0, 0, 0}, {10, 0, 0}, {10, 10, 0}, {0, 10, 0}, {5, 5, 0}};
  graph.radius_mm = {1, 1, 1, 1, 1};
  // Edges a-b, b-c, c-d, d-a, a-e, e-c (the diagonal through e).
  const std::vector<std::vector<int>> rows = {{1, 3, 4}, {0, 2}, {1, 3, 4}, {2, 0}, {0, 2}};
  graph.neighbour_offsets = {0};
  for (const auto& row : rows) {
    graph.neighbours.insert(graph.neighbours.end(), row.begin(), row.end());
    graph.neighbour_offsets.push_back(graph.neighbours.size());
  }
  const auto through_e_leaves = [](int a, int b) { return a == 4 || b == 4; };
  const auto paths = minimal_paths_inside(graph, 0, {2}, through_e_leaves);
  ASSERT_EQ(paths.size(), 1u);
  ASSERT_EQ(paths[0].size(), 3u);
  EXPECT_EQ(paths[0][0], 0);
  EXPECT_TRUE(paths[0][1] == 1 || paths[0][1] == 3);
  EXPECT_EQ(paths[0][2], 2);
  // Without the check the diagonal wins: the test above is not passing by accident.
  EXPECT_EQ(backtrack(minimal_path_tree(graph, 0), 2), (std::vector<int>{0, 4, 2}));
}

// Two separate open tubes in one mesh, the outlet in the other one: an Error naming the outlet.
TEST_F(CenterlinesTest, UnreachableOutletIsAnError) {
  test::TubeSpec spec;
  spec.axis = [](double t) { return Vec3{0.0, 0.0, 20.0 * t}; };
  spec.radius = [](double) { return 2.0; };
  spec.n_rings = 100;
  TriangleMesh mesh = test::make_tube(spec);
  const TriangleMesh second = [&] {
    test::TubeSpec shifted = spec;
    shifted.axis = [](double t) { return Vec3{10.0, 0.0, 20.0 * t}; };
    return test::make_tube(shifted);
  }();
  const int offset = static_cast<int>(mesh.vertices_mm.size());
  mesh.vertices_mm.insert(mesh.vertices_mm.end(), second.vertices_mm.begin(), second.vertices_mm.end());
  for (const auto& t : second.triangles)
    mesh.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  const std::filesystem::path folder = std::filesystem::temp_directory_path() / "hepaflow_test_centerlines";
  std::filesystem::create_directories(folder);
  const std::filesystem::path outlets = folder / "outlets.csv";
  write_text_atomically(outlets, "# outlet points, mm, LPS\nx_mm,y_mm,z_mm\n0,0,20\n10,0,20\n");
  CenterlineOptions options;
  options.inlet = {0.0, 0.0, 0.0};
  options.outlets = outlets;
  try {
    compute_centerlines(mesh, options, "two_tubes.stl");
    FAIL() << "an unreachable outlet was accepted";
  } catch (const Error& error) {
    EXPECT_EQ(error.file(), std::filesystem::path("two_tubes.stl"));
    EXPECT_NE(error.item().find("outlet 1"), std::string::npos) << error.what();
    EXPECT_NE(error.problem().find("cannot be reached"), std::string::npos) << error.what();
  }
  std::filesystem::remove_all(folder);
}

// Three triangles on one edge: refused, naming the edge.
TEST_F(CenterlinesTest, NonManifoldSurfaceIsRefused) {
  TriangleMesh mesh;
  mesh.vertices_mm = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}};
  mesh.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
  try {
    cap_open_ends(mesh, "fin.stl");
    FAIL() << "a non-manifold edge was accepted";
  } catch (const Error& error) {
    EXPECT_NE(error.item().find("edge"), std::string::npos) << error.what();
    EXPECT_NE(error.problem().find("non-manifold"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace hepaflow
