// The graph stage on synthetic centerlines of known trees: topology, lengths, radii, junction
// correction, trifurcations, cleaning, tiny cycles, and the two centerline layouts.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "graph/centerline_io.h"
#include "graph/graph_stage.h"
#include "graph/tree_builder.h"
#include "pipeline/progress.h"
#include "synthetic_tree.h"

namespace hepaflow {
namespace {

using testing::PathStyle;
using testing::TrueTree;

Eigen::Vector3d tilt(const Eigen::Vector3d& axis, const Eigen::Vector3d& towards, double degrees) {
  const double a = degrees * std::numbers::pi / 180.0;
  const Eigen::Vector3d n = (towards - towards.dot(axis.normalized()) * axis.normalized()).normalized();
  return std::cos(a) * axis.normalized() + std::sin(a) * n;
}

// Two generations: a root, two daughters (one tapered), and two granddaughters (one curved).
TrueTree two_generation_tree() {
  TrueTree tree;
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  tree.add_root({0, 0, 0}, z, 40.0, 4.0, 4.0);
  const Eigen::Vector3d d1 = tilt(z, Eigen::Vector3d::UnitX(), 35.0);
  const Eigen::Vector3d d2 = tilt(z, -Eigen::Vector3d::UnitX(), 35.0);
  const int v1 = tree.add_vessel(0, d1, 30.0, 3.0, 3.0);
  tree.add_vessel(0, d2, 35.0, 2.8, 2.2);  // tapered: 21% over its length
  tree.add_vessel(v1, tilt(d1, Eigen::Vector3d::UnitY(), 35.0), 25.0, 2.0, 2.0, 1.0 / 40.0,
                  Eigen::Vector3d::UnitX());
  tree.add_vessel(v1, tilt(d1, -Eigen::Vector3d::UnitY(), 35.0), 22.0, 1.8, 1.8);
  return tree;
}

GraphResult build(const std::vector<CenterlinePolyline>& paths, GraphOptions options = {}) {
  Progress::set_quiet(true);
  return build_network(paths, LengthUnit::kMillimetre, options, "synthetic.vtp");
}

// Topology equals the truth: same vessel count, every vessel matched to a distinct true vessel, and
// the parent of each matched vessel is the match of its parent.
void expect_same_topology(const Network& network, const TrueTree& truth, const std::vector<int>& match) {
  ASSERT_EQ(network.vessels.size(), truth.vessels().size());
  std::vector<int> seen(truth.vessels().size(), 0);
  for (std::size_t i = 0; i < network.vessels.size(); ++i) {
    ASSERT_GE(match[i], 0);
    ++seen[static_cast<std::size_t>(match[i])];
    const Vessel& v = network.vessels[i];
    const int true_parent = truth.vessels()[static_cast<std::size_t>(match[i])].parent;
    if (!v.parent) {
      EXPECT_EQ(true_parent, -1) << "the root must match the true root";
    } else {
      EXPECT_EQ(match[static_cast<std::size_t>(*v.parent)], true_parent) << "vessel " << v.id;
    }
  }
  for (int count : seen) EXPECT_EQ(count, 1) << "each true vessel is matched exactly once";
}

TEST(GraphTree, TwoGenerationTreeHasTheTrueTopologyLengthsAndRadii) {
  const TrueTree truth = two_generation_tree();
  const GraphResult result = build(truth.vmtk_paths(PathStyle{}));
  const Network& network = result.network;
  const std::vector<int> match = testing::match_vessels(network, truth);
  expect_same_topology(network, truth, match);
  EXPECT_TRUE(result.removals.empty());
  for (std::size_t i = 0; i < network.vessels.size(); ++i) {
    const Vessel& v = network.vessels[i];
    const testing::TrueVessel& t = truth.vessels()[static_cast<std::size_t>(match[i])];
    // 10%: the acceptance bound. The corrected junction lies within a fraction of a radius of
    // the branch point, a few percent of these 22-40 mm vessels; radii carry 2% noise.
    EXPECT_NEAR(v.length, t.length(), 0.10 * t.length()) << "vessel " << v.id;
    EXPECT_NEAR(v.radius_in, t.radius_in, 0.10 * t.radius_in) << "vessel " << v.id;
    EXPECT_NEAR(v.radius_out, t.radius_out, 0.10 * t.radius_out) << "vessel " << v.id;
    EXPECT_LT(v.radius_sd, 0.1 * t.radius_in) << "vessel " << v.id;
  }
  // The tapered vessel keeps its taper; the constant ones do not get one.
  for (std::size_t i = 0; i < network.vessels.size(); ++i) {
    const testing::TrueVessel& t = truth.vessels()[static_cast<std::size_t>(match[i])];
    const Vessel& v = network.vessels[i];
    if (t.radius_in != t.radius_out) {
      EXPECT_GT(v.radius_in - v.radius_out, 0.5 * (t.radius_in - t.radius_out)) << "vessel " << v.id;
    } else {
      EXPECT_EQ(v.radius_in, v.radius_out) << "vessel " << v.id;
    }
  }
}

TEST(GraphTree, IdsAreBreadthFirstFromTheRoot) {
  const GraphResult result = build(two_generation_tree().vmtk_paths(PathStyle{}));
  const Network& network = result.network;
  ASSERT_FALSE(network.vessels.front().parent.has_value());
  // Breadth-first: a vessel's children come after every vessel of a smaller depth, in id order.
  std::vector<int> depth(network.vessels.size(), 0);
  for (const Vessel& v : network.vessels) {
    if (v.parent) depth[static_cast<std::size_t>(v.id)] = depth[static_cast<std::size_t>(*v.parent)] + 1;
  }
  for (std::size_t i = 1; i < depth.size(); ++i) EXPECT_LE(depth[i - 1], depth[i]);
  // Each vessel is oriented from the inlet: its first point is its parent's last.
  for (const Vessel& v : network.vessels) {
    if (!v.parent) continue;
    const Vessel& parent = network.vessels[static_cast<std::size_t>(*v.parent)];
    EXPECT_LT((position_of(v.points.front()) - position_of(parent.points.back())).norm(), 1e-9);
  }
}

TEST(GraphTree, JunctionInsideABulbMovesToWithinOneRadiusOfTheBranchPoint) {
  TrueTree truth;
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  const double parent_radius = 3.0;
  truth.add_root({0, 0, 0}, z, 40.0, parent_radius, parent_radius);
  truth.add_vessel(0, tilt(z, Eigen::Vector3d::UnitX(), 40.0), 30.0, 2.4, 2.4);
  truth.add_vessel(0, tilt(z, -Eigen::Vector3d::UnitX(), 40.0), 30.0, 2.4, 2.4);
  PathStyle style;
  style.corner_radii = 2.0;  // the paths part two parent radii before the branch point, inside the bulb
  style.flare = 0.4;
  const Eigen::Vector3d branch_point = truth.vessels()[0].axis.back();

  GraphOptions raw_options;
  raw_options.correct_junctions = false;
  const GraphResult raw = build(truth.vmtk_paths(style), raw_options);
  ASSERT_EQ(raw.network.vessels.size(), 3u);
  const double raw_error = (position_of(raw.network.vessels[0].points.back()) - branch_point).norm();
  // The premise: without correction the junction sits well inside the bulb, more than a radius off.
  EXPECT_GT(raw_error, 1.2 * parent_radius);

  const GraphResult corrected = build(truth.vmtk_paths(style));
  ASSERT_EQ(corrected.network.vessels.size(), 3u);
  ASSERT_EQ(corrected.junction_shifts.size(), 1u);
  const double corrected_error =
      (position_of(corrected.network.vessels[0].points.back()) - branch_point).norm();
  // The bound: within one (parent) radius of the true branch point.
  EXPECT_LT(corrected_error, parent_radius);
  // Daughters start at the corrected junction, and the parent ends there.
  for (int child : corrected.network.vessels[0].children) {
    const Vessel& v = corrected.network.vessels[static_cast<std::size_t>(child)];
    EXPECT_LT(
        (position_of(v.points.front()) - position_of(corrected.network.vessels[0].points.back())).norm(),
        1e-9);
  }
  // The root grows by what the daughters lose: the root is now within 10% of its true 40 mm.
  EXPECT_NEAR(corrected.network.vessels[0].length, 40.0, 4.0);
}

// A root along z with `n` daughters of one radius leaving its end together, evenly around it and
// `tilt_degrees` off its axis.
TrueTree root_with_daughters_leaving_together(int n, double root_radius, double daughter_radius,
                                              double tilt_degrees) {
  TrueTree truth;
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  truth.add_root({0, 0, 0}, z, 40.0, root_radius, root_radius);
  for (int k = 0; k < n; ++k) {
    const double around = 2.0 * std::numbers::pi * k / n;
    truth.add_vessel(0, tilt(z, Eigen::Vector3d(std::cos(around), std::sin(around), 0.0), tilt_degrees), 30.0,
                     daughter_radius, daughter_radius);
  }
  return truth;
}

TEST(GraphTree, ThreeDaughtersLeavingTogetherFormOneTrifurcation) {
  const TrueTree truth = root_with_daughters_leaving_together(3, 4.0, 2.5, 40.0);
  const GraphResult result = build(truth.vmtk_paths(PathStyle{}));
  const std::vector<int> match = testing::match_vessels(result.network, truth);
  expect_same_topology(result.network, truth, match);
  EXPECT_EQ(result.network.vessels[0].children.size(), 3u);
}

// Six daughters leaving together, as the branches that a bulb or a thick slice brings together at one
// spot: no junction gets more than junction_max_daughters (4), each daughter is still a vessel of its
// own ending where its true vessel does, and the vessel between the junctions runs along the axis.
TEST(GraphTree, SixDaughtersLeavingTogetherMakeJunctionsOfAtMostFour) {
  const TrueTree truth = root_with_daughters_leaving_together(6, 5.0, 1.5, 50.0);
  GraphOptions no_limit;
  no_limit.junctions.max_daughters = 0;
  const GraphResult unlimited = build(truth.vmtk_paths(PathStyle{}), no_limit);
  // The premise: traced without the limit, one junction of six.
  ASSERT_EQ(unlimited.network.vessels[0].children.size(), 6U);

  const GraphResult result = build(truth.vmtk_paths(PathStyle{}));
  std::size_t most_daughters = 0;
  for (const Vessel& v : result.network.vessels) most_daughters = std::max(most_daughters, v.children.size());
  EXPECT_LE(most_daughters, 4U);
  const std::vector<int> terminals = result.network.terminal_ids();
  std::printf("measured: six daughters leaving together: %zu vessels; root %zu daughters;",
              result.network.vessels.size(), result.network.vessels[0].children.size());
  for (const Vessel& v : result.network.vessels) {
    if (v.parent && !v.is_terminal()) std::printf(" vessel %d between junctions, %.2f mm", v.id, v.length);
  }
  std::printf("\n");
  ASSERT_EQ(terminals.size(), 6U);
  std::vector<int> reached;
  for (int id : terminals) {
    const Eigen::Vector3d end =
        position_of(result.network.vessels[static_cast<std::size_t>(id)].points.back());
    reached.push_back(truth.nearest_vessel(end));
  }
  std::sort(reached.begin(), reached.end());
  EXPECT_EQ(std::unique(reached.begin(), reached.end()), reached.end()) << "a daughter is traced twice";
  EXPECT_EQ(reached.front(), 1);
}

// A trifurcation whose third daughter leaves late: two daughters 20 degrees apart stay inside each
// other's spheres until about r/sin(20) = 3 of their radii past the branch point, more than the tree
// builder's junction_merge_radii after the third has left them, so the centerlines trace two
// bifurcations with a short vessel between them (raw junctions 2.1 mm apart, measured). Both corrected
// junctions lie at the branch point (1.7 mm, a third of the short vessel's radius, apart), and are
// merged into one trifurcation.
TEST(GraphTree, TrifurcationWhoseThirdDaughterLeavesLateIsOneJunction) {
  TrueTree truth;
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  const double root_radius = 4.0;
  truth.add_root({0, 0, 0}, z, 40.0, root_radius, root_radius);
  truth.add_vessel(0, tilt(z, Eigen::Vector3d::UnitX(), 50.0), 30.0, 2.8, 2.8);
  const Eigen::Vector3d pair_axis = tilt(z, -Eigen::Vector3d::UnitX(), 30.0);
  truth.add_vessel(0, tilt(pair_axis, Eigen::Vector3d::UnitY(), 10.0), 30.0, 2.5, 2.5);
  truth.add_vessel(0, tilt(pair_axis, -Eigen::Vector3d::UnitY(), 10.0), 30.0, 2.5, 2.5);
  const Eigen::Vector3d branch_point = truth.vessels()[0].axis.back();

  // The premise: without merging, two junctions.
  GraphOptions unmerged;
  unmerged.junctions.min_separation_radii = 0.0;
  const GraphResult traced = build(truth.vmtk_paths(PathStyle{}), unmerged);
  ASSERT_EQ(traced.network.vessels.size(), 5u);
  ASSERT_EQ(traced.network.vessels[0].children.size(), 2u);

  const GraphResult result = build(truth.vmtk_paths(PathStyle{}));
  const std::vector<int> match = testing::match_vessels(result.network, truth);
  expect_same_topology(result.network, truth, match);
  ASSERT_EQ(result.network.vessels[0].children.size(), 3u);
  ASSERT_EQ(result.removals.size(), 1u);
  EXPECT_NE(result.removals.front().find("close junctions merged"), std::string::npos);
  // The merged junction is corrected with all three daughters' axes: within a root radius of the
  // branch point, the bound of JunctionInsideABulbMovesToWithinOneRadiusOfTheBranchPoint.
  const double junction_error = (position_of(result.network.vessels[0].points.back()) - branch_point).norm();
  std::printf(
      "measured: late trifurcation: merged junction %.2f mm (%.2f root radii) from the branch point\n",
      junction_error, junction_error / root_radius);
  EXPECT_LT(junction_error, root_radius);
  // 10%: the bound, as for the two-generation tree.
  for (std::size_t i = 0; i < result.network.vessels.size(); ++i) {
    const testing::TrueVessel& t = truth.vessels()[static_cast<std::size_t>(match[i])];
    EXPECT_NEAR(result.network.vessels[i].length, t.length(), 0.10 * t.length()) << "vessel " << i;
  }
}

// Two bifurcations 3 radii (of the vessel between them) apart are two junctions: the vessel between
// them is resolved, its corrected junctions are about its length apart, three times the merging
// threshold.
TEST(GraphTree, BifurcationsThreeRadiiApartStayTwoJunctions) {
  TrueTree truth;
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  truth.add_root({0, 0, 0}, z, 40.0, 4.0, 4.0);
  truth.add_vessel(0, tilt(z, Eigen::Vector3d::UnitX(), 45.0), 30.0, 2.8, 2.8);
  const double short_radius = 3.2;
  const Eigen::Vector3d short_axis = tilt(z, -Eigen::Vector3d::UnitX(), 30.0);
  const int short_idx = truth.add_vessel(0, short_axis, 3.0 * short_radius, short_radius, short_radius);
  truth.add_vessel(short_idx, tilt(short_axis, Eigen::Vector3d::UnitY(), 35.0), 25.0, 2.4, 2.4);
  truth.add_vessel(short_idx, tilt(short_axis, -Eigen::Vector3d::UnitY(), 35.0), 25.0, 2.4, 2.4);

  const GraphResult result = build(truth.vmtk_paths(PathStyle{}));
  const std::vector<int> match = testing::match_vessels(result.network, truth);
  expect_same_topology(result.network, truth, match);
  EXPECT_TRUE(result.removals.empty());
  for (std::size_t i = 0; i < result.network.vessels.size(); ++i) {
    if (match[i] != short_idx) continue;
    const Vessel& v = result.network.vessels[i];
    const double separation = (position_of(v.points.back()) - position_of(v.points.front())).norm();
    std::printf(
        "measured: short vessel of 3 radii: corrected junctions %.2f mm (%.2f radii) apart, length %.2f mm\n",
        separation, separation / short_radius, v.length);
    // Within a radius of its true length: each corrected junction is good to half a radius.
    EXPECT_NEAR(v.length, 3.0 * short_radius, short_radius);
  }
}

TEST(GraphTree, SpuriousShortBranchIsRemovedAndReported) {
  // A stub on the side of a straight vessel reaching a millimetre past its wall, its sphere shrinking
  // into the wall (1.5 to 0.5 mm): a surface bump, whose lumen reaches 5.5 mm from the axis, less than
  // the rule's 1.5 parent radii (6 mm).
  TrueTree with_stub;
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  with_stub.add_root({0, 0, 0}, z, 40.0, 4.0, 4.0);
  with_stub.add_vessel(0, z, 35.0, 4.0, 4.0);
  with_stub.add_vessel(0, Eigen::Vector3d::UnitX(), 5.0, 1.5, 0.5);
  const GraphResult result = build(with_stub.vmtk_paths(PathStyle{}));
  // The stub goes, and the root and its straight continuation become one vessel of 75 mm.
  ASSERT_EQ(result.network.vessels.size(), 1u);
  EXPECT_NEAR(result.network.vessels[0].length, 75.0, 0.05 * 75.0);  // 5%: noise and the point spacing only
  ASSERT_EQ(result.removals.size(), 1u);
  EXPECT_NE(result.removals.front().find("spurious branch"), std::string::npos);

  GraphOptions keep_all;
  keep_all.cleaning = CleaningOptions::keep_all();
  EXPECT_EQ(build(with_stub.vmtk_paths(PathStyle{}), keep_all).network.vessels.size(), 3u);
}

TEST(GraphTree, AShortRealBranchWhoseLumenReachesTwoParentRadiiIsKept) {
  // A daughter 7 mm long and 2.5 mm in radius off a 4 mm vessel, at 50 degrees, whose centerline ends
  // with its sphere still full: the traced line, from where it parts from the trunk's, is shorter
  // than 2 parent radii (8 mm; the rule is 1.5, 6 mm) (it was removed when the rule judged the
  // line alone), but the lumen it shows reaches a sphere radius farther, past the rule. (A 5 mm stub
  // reaching 1 mm past the wall, its sphere shrinking to 0.5 mm, still goes:
  // SpuriousShortBranchIsRemovedAndReported.)
  TrueTree tree;
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  tree.add_root({0, 0, 0}, z, 40.0, 4.0, 4.0);
  tree.add_vessel(0, z, 35.0, 4.0, 4.0);
  tree.add_vessel(0, tilt(z, Eigen::Vector3d::UnitX(), 50.0), 7.0, 2.5, 2.5);
  GraphOptions keep_all;
  keep_all.cleaning = CleaningOptions::keep_all();
  const GraphResult traced = build(tree.vmtk_paths(PathStyle{}), keep_all);
  ASSERT_EQ(traced.network.vessels.size(), 3u);
  const GraphResult result = build(tree.vmtk_paths(PathStyle{}));
  EXPECT_EQ(result.network.vessels.size(), 3u);
  EXPECT_TRUE(result.removals.empty());
}

TEST(GraphTree, ABluntEndJustPastAJunctionIsNoVesselOfItsOwn) {
  // A 3 mm vessel that gives off a 2.5 mm daughter at 60 degrees and ends 2 mm later, bluntly, its
  // sphere still full: the 2 mm stub's lumen reaches 2 + 3 = 5 mm from the branch point, past the
  // length rule's 1.5 parent radii (4.5 mm), but only 2 mm (0.67 of its 3 mm radius) beyond the end
  // sphere of its parent: its centerline never leaves the parent's lumen (min_exit_radii). What a
  // thick CT slice makes of a vessel that the segmentation loses just past a branch.
  TrueTree tree;
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  tree.add_root({0, 0, 0}, z, 40.0, 3.0, 3.0);
  tree.add_vessel(0, tilt(z, Eigen::Vector3d::UnitX(), 60.0), 25.0, 2.5, 2.5);
  tree.add_vessel(0, z, 2.0, 3.0, 3.0);
  GraphOptions length_rule_only;
  length_rule_only.cleaning.min_exit_radii = -1.0;
  EXPECT_EQ(build(tree.vmtk_paths(PathStyle{}), length_rule_only).network.vessels.size(), 3u);
  const GraphResult result = build(tree.vmtk_paths(PathStyle{}));
  // The stub goes; the parent and its remaining daughter become one vessel of 40 + 25 mm.
  ASSERT_EQ(result.network.vessels.size(), 1u);
  EXPECT_NEAR(result.network.vessels[0].length, 65.0, 0.05 * 65.0);  // 5%: noise and the point spacing
  ASSERT_EQ(result.removals.size(), 1u);
  EXPECT_NE(result.removals.front().find("no lumen of its own"), std::string::npos);
}

TEST(GraphTree, ADaughterThatLeavesItsParentsWallByTwoRadiiIsKept) {
  // The same junction with a daughter 6 mm long and 2 mm in radius at 45 degrees: it leaves the 3 mm
  // parent's wall and runs on as a tube of its own, reaching well over one radius beyond the parent's
  // lumen. Both rules keep it.
  TrueTree tree;
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  tree.add_root({0, 0, 0}, z, 40.0, 3.0, 3.0);
  tree.add_vessel(0, z, 30.0, 3.0, 3.0);
  tree.add_vessel(0, tilt(z, Eigen::Vector3d::UnitX(), 45.0), 6.0, 2.0, 2.0);
  const GraphResult result = build(tree.vmtk_paths(PathStyle{}));
  EXPECT_EQ(result.network.vessels.size(), 3u);
  EXPECT_TRUE(result.removals.empty());
}

TEST(GraphTree, TinyCycleIsRemovedAndReported) {
  // Two paths that part around a small hole in the trunk and rejoin 6 mm later, then really split.
  TrueTree truth;
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  truth.add_root({0, 0, 0}, z, 40.0, 3.0, 3.0);
  truth.add_vessel(0, tilt(z, Eigen::Vector3d::UnitX(), 40.0), 25.0, 2.2, 2.2);
  truth.add_vessel(0, tilt(z, -Eigen::Vector3d::UnitX(), 40.0), 25.0, 2.2, 2.2);
  std::vector<CenterlinePolyline> paths = truth.vmtk_paths(PathStyle{});
  // Path 1 detours sideways by up to 1.5 radii between z = 15 and z = 21 mm.
  for (CenterlinePoint& p : paths[1]) {
    const double z_mm = p.position[2];
    if (z_mm > 15.0 && z_mm < 21.0) p.position[1] += 4.5 * std::sin(std::numbers::pi * (z_mm - 15.0) / 6.0);
  }
  const GraphResult result = build(paths);
  const std::vector<int> match = testing::match_vessels(result.network, truth);
  expect_same_topology(result.network, truth, match);
  ASSERT_EQ(result.removals.size(), 1u);
  EXPECT_NE(result.removals.front().find("tiny cycle"), std::string::npos);
}

TEST(GraphTree, SplitLayoutGivesTheSameTreeAsOnePathPerOutlet) {
  const TrueTree truth = two_generation_tree();
  Centerlines split;
  split.lines = truth.split_pieces(PathStyle{});
  const std::vector<CenterlinePolyline> joined = paths_from_inlet(split, "split.vtp");
  EXPECT_EQ(joined.size(), truth.terminals().size());
  const GraphResult from_split = build(joined);
  const GraphResult from_vmtk = build(truth.vmtk_paths(PathStyle{}));
  expect_same_topology(from_split.network, truth, testing::match_vessels(from_split.network, truth));
  expect_same_topology(from_vmtk.network, truth, testing::match_vessels(from_vmtk.network, truth));
  const std::vector<int> match_split = testing::match_vessels(from_split.network, truth);
  const std::vector<int> match_vmtk = testing::match_vessels(from_vmtk.network, truth);
  for (std::size_t i = 0; i < match_split.size(); ++i) {
    const auto j = static_cast<std::size_t>(std::find(match_vmtk.begin(), match_vmtk.end(), match_split[i]) -
                                            match_vmtk.begin());
    ASSERT_LT(j, match_vmtk.size());
    // 10% apart at most: each is within 10% of the truth by the test above.
    EXPECT_NEAR(from_split.network.vessels[i].length, from_vmtk.network.vessels[j].length,
                0.1 * from_vmtk.network.vessels[j].length);
  }
}

TEST(GraphTree, LinesRunningOutletToInletAreReversed) {
  const TrueTree truth = two_generation_tree();
  Centerlines reversed;
  reversed.lines = truth.vmtk_paths(PathStyle{});
  for (CenterlinePolyline& line : reversed.lines) std::reverse(line.begin(), line.end());
  const GraphResult result = build(paths_from_inlet(reversed, "reversed.vtp"));
  expect_same_topology(result.network, truth, testing::match_vessels(result.network, truth));
}

// Issue 16 (found by scripts/bad_input_sweep.sh): 10 000 centerlines sharing a 20 mm trunk and ending
// 0.001 mm apart past it (the sweep's "10000 lines") took 106 s in `graph`: each line that ends at the
// junction was compared with every daughter made before it, though a line that ends there runs with
// none beyond it. It is now compared with none; the tree is the same (the trunk alone: the ends are
// removed, each reported) and comes in about a second. Nothing is timed here: the test holds the tree.
TEST(GraphTree, ManyLinesEndingTogetherPastATrunkGiveTheTrunkAndAReportPerLine) {
  constexpr int kLines = 10000;
  CenterlinePolyline trunk;
  for (int i = 0; i < 40; ++i) trunk.push_back(make_point({0.0, 0.0, 0.5 * i}, 3.0));
  std::vector<CenterlinePolyline> paths(kLines, trunk);
  for (int k = 0; k < kLines; ++k) {
    for (int j = 0; j < 3; ++j) paths[k].push_back(make_point({0.001 * k, 1.0, 20.0 + 0.01 * j}, 0.5));
  }
  const GraphResult result = build(paths);
  EXPECT_EQ(result.network.vessels.size(), 1u);
  EXPECT_EQ(result.removals.size(), static_cast<std::size_t>(kLines));
}

// Issue 16: the test of a terminal's own lumen compared each of its points with every point of every
// other vessel whose box came near, and at a junction of many daughters every daughter's box holds the
// junction: quadratic in the daughters (1000 thin daughters of one trunk, 9 s in `graph`; 2000, 28 s).
// The spheres are now found through a k-d tree (the same distances, exactly): the tree is the star,
// every daughter a terminal of the root, in 2.5 s and 4.9 s. Nothing is timed here.
TEST(GraphTree, ManyThinDaughtersOfOneJunctionAreEachAVessel) {
  constexpr int kDaughters = 1000;
  CenterlinePolyline trunk;
  for (int i = 0; i <= 40; ++i) trunk.push_back(make_point({0.0, 0.0, 0.5 * i}, 3.0));
  // Directions spread evenly (golden angle) over the cap within 60 degrees of the trunk's axis, 0.06
  // rad apart or more: a daughter of radius 0.05 mm leaves its neighbours' spheres within a millimetre.
  std::vector<CenterlinePolyline> paths;
  const double golden_angle = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (int k = 0; k < kDaughters; ++k) {
    const double cos_polar = 1.0 - 0.5 * (k + 0.5) / kDaughters;
    const double sin_polar = std::sqrt(1.0 - cos_polar * cos_polar);
    const Eigen::Vector3d direction(sin_polar * std::cos(golden_angle * k),
                                    sin_polar * std::sin(golden_angle * k), cos_polar);
    CenterlinePolyline path = trunk;
    for (int i = 1; i <= 40; ++i)
      path.push_back(make_point(Eigen::Vector3d(0.0, 0.0, 20.0) + 0.5 * i * direction, 0.05));
    paths.push_back(std::move(path));
  }
  // Without the daughter limit, which would make the star a chain of junctions.
  GraphOptions no_limit;
  no_limit.junctions.max_daughters = 0;
  const GraphResult result = build(paths, no_limit);
  ASSERT_EQ(result.network.vessels.size(), static_cast<std::size_t>(kDaughters) + 1);
  EXPECT_EQ(result.network.vessels[0].children.size(), static_cast<std::size_t>(kDaughters));
  EXPECT_TRUE(result.removals.empty());
}

}  // namespace
}  // namespace hepaflow
