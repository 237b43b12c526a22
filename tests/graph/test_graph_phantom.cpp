// The graph stage rebuilds the phantom's truth trees (phantom/phantom.h, default options: the portal
// vein from 6.5 mm to about 2 mm radius, the hepatic artery from 3.25 mm to 1.2 mm, Murray-law trees
// with a trifurcation at each root, curved vessels, 5-11 radii long) from VMTK-style centerlines made of
// the truth's own points: one path per outlet from the inlet, trunks repeated.
//
// The truth's length of a vessel is the arc of its centerline between branch points (the phantom
// samples each vessel from its parent's end); the graph stage measures the arc between corrected
// junctions, which it places where the vessels' axes meet (junction_correction.h), so the two
// definitions agree wherever the junctions land on the branch points.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <limits>

#include "graph/graph_stage.h"
#include "phantom/phantom.h"
#include "pipeline/progress.h"
#include "tests/graph/truth_matching.h"

namespace hepaflow {
namespace {

struct Tally {
  int n_vessels = 0;
  int n_resolved = 0;  // at least 3 voxels across
  int n_short = 0;     // of those, shorter than 5 of their radii
  double worst_length_error = 0.0;
  double worst_short_length_error_radii = 0.0;
  double worst_radius_error = 0.0;
  double worst_junction_error_radii = 0.0;
};

Tally rebuild_and_compare(const Network& truth, double voxel_mm, const std::string& label,
                          const GraphOptions& options) {
  const GraphResult result = build_network(test::paths_of(truth), LengthUnit::kMillimetre, options, label);
  const Network& built = result.network;
  for (const std::string& removal : result.removals) std::printf("%s: %s\n", label.c_str(), removal.c_str());
  Tally tally;
  tally.n_vessels = static_cast<int>(built.vessels.size());
  // Topology: the same vessel count, each built vessel matched (by its midpoint) to a distinct truth
  // vessel, whose parent is the match of the built vessel's parent.
  EXPECT_EQ(built.vessels.size(), truth.vessels.size()) << label;
  EXPECT_TRUE(result.removals.empty()) << label;
  if (built.vessels.size() != truth.vessels.size()) return tally;
  const std::vector<int> match = test::match_by_midpoint(built, truth);
  EXPECT_TRUE(test::matches_are_distinct(match)) << label << ": a truth vessel matched twice";

  for (const Vessel& v : built.vessels) {
    const Vessel& t = truth.vessels[static_cast<std::size_t>(match[static_cast<std::size_t>(v.id)])];
    EXPECT_EQ(test::topology_mismatch(v, truth, match), "") << label;

    // The rule, for every vessel at least 3 voxels across (smaller ones are not resolved by
    // the image the centerlines would come from): mean radius within 10% of the truth, and length
    // within 10% -- or, for a vessel shorter than 5 of its own radii, within half its radius. A
    // junction is a region of shared lumen about a radius long, not a sharp feature: the corrected
    // junctions land up to 0.5 daughter radii from the branch points (printed below), so a length
    // is determined to about half a radius, which is 10% only from 5 radii on. The phantom grows
    // vessels down to 2 of their own radii long (TreeSpec::min_length_mm, phantom/tree_generator.h).
    const double r = 0.5 * (v.radius_in + v.radius_out);
    const double r_true = 0.5 * (t.radius_in + t.radius_out);
    const double length_error = std::abs(v.length - t.length) / t.length;
    const double radius_error = std::abs(r - r_true) / r_true;
    if (2.0 * std::min(t.radius_in, t.radius_out) >= 3.0 * voxel_mm) {
      ++tally.n_resolved;
      const bool is_short = t.length < 5.0 * r_true;
      tally.n_short += is_short ? 1 : 0;
      if (!is_short) tally.worst_length_error = std::max(tally.worst_length_error, length_error);
      tally.worst_short_length_error_radii = std::max(
          tally.worst_short_length_error_radii, is_short ? std::abs(v.length - t.length) / r_true : 0.0);
      tally.worst_radius_error = std::max(tally.worst_radius_error, radius_error);
      EXPECT_LE(std::abs(v.length - t.length), is_short ? 0.5 * r_true : 0.1 * t.length)
          << label << ": vessel " << v.id << " (truth " << t.id << ") length " << v.length << ", truth "
          << t.length << ", radius " << r_true;
      EXPECT_LE(radius_error, 0.10) << label << ": vessel " << v.id << " (truth " << t.id << ") radius " << r
                                    << ", truth " << r_true;
    }
    // The corrected junction (this vessel's outlet, if it branches) lies on the branch point, within
    // a daughter radius -- the bound for the junction correction.
    if (!v.children.empty()) {
      const double branch_error = (position_of(v.points.back()) - position_of(t.points.back())).norm();
      double smallest_daughter_radius = std::numeric_limits<double>::infinity();
      for (int child : t.children) {
        smallest_daughter_radius =
            std::min(smallest_daughter_radius, truth.vessels[static_cast<std::size_t>(child)].radius_in);
      }
      tally.worst_junction_error_radii =
          std::max(tally.worst_junction_error_radii, branch_error / smallest_daughter_radius);
      EXPECT_LT(branch_error, smallest_daughter_radius)
          << label << ": junction at the end of vessel " << v.id;
    }
  }
  return tally;
}

TEST(GraphPhantom, RebuiltTreesEqualTheTruthInTopologyLengthsAndRadii) {
  Progress::set_quiet(true);
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    PhantomOptions phantom;
    phantom.seed = seed;
    const PhantomTrees trees = grow_phantom_trees(phantom);
    const double voxel_mm = phantom.voxel_size_mm.front();
    for (const Network* truth : {&trees.portal_vein, &trees.hepatic_artery}) {
      const std::string label = "seed " + std::to_string(seed) + " " + truth->name;
      // The default cleaning rule (a terminal vessel shorter than 1.5 parent radii is a bump) removes
      // only the truth's shortest terminals: the phantom grows terminals down to 2 of their own radii
      // (phantom/tree_generator.h), which protrude past the parent's wall by about one of their own
      // radii, as a bump would. Each removal must be one of those (shorter than 2.5 parent radii).
      const GraphResult cleaned =
          build_network(test::paths_of(*truth), LengthUnit::kMillimetre, GraphOptions{}, label);
      EXPECT_LE(cleaned.network.vessels.size() + cleaned.removals.size(), truth->vessels.size() + 1) << label;
      for (const std::string& removal : cleaned.removals)
        std::printf("%s (default cleaning): %s\n", label.c_str(), removal.c_str());
      int n_short_terminals = 0;
      for (const Vessel& t : truth->vessels) {
        if (!t.parent || !t.is_terminal()) continue;
        const Vessel& p = truth->vessels[static_cast<std::size_t>(*t.parent)];
        n_short_terminals += t.length < 2.5 * 0.5 * (p.radius_in + p.radius_out) ? 1 : 0;
      }
      EXPECT_LE(static_cast<int>(cleaned.removals.size()), n_short_terminals) << label;
      // The paths are the truth's own points, with nothing spurious to clean: compared with cleaning off.
      GraphOptions options;
      options.cleaning = CleaningOptions::keep_all();
      const Tally tally = rebuild_and_compare(*truth, voxel_mm, label, options);
      std::printf(
          "%s: %d vessels, %d at least 3 voxels across (%d shorter than 5 radii); worst length error %.1f%% "
          "(short vessels: %.2f radii), worst radius error %.1f%%; worst junction %.2f daughter radii from "
          "the branch point\n",
          label.c_str(), tally.n_vessels, tally.n_resolved, tally.n_short, 100.0 * tally.worst_length_error,
          tally.worst_short_length_error_radii, 100.0 * tally.worst_radius_error,
          tally.worst_junction_error_radii);
    }
  }
}

}  // namespace
}  // namespace hepaflow
