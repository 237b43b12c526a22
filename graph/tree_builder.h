// From centerline paths (one per outlet, each from the common inlet, trunks repeated) to a labeled
// directed tree of vessels: the paper's "Labeled Directed Graph" step.
//
// Two paths belong to the same vessel while each stays inside the other's maximum inscribed spheres
// (the test VMTK's branch extraction uses: a point p of path a is inside path b while
// |p - b(p)| <= f·r_b(p), b(p) the nearest point of b and r_b its radius there, f = sphere_fraction).
// The group of all paths is split recursively: the first separation in a group marks a junction,
// placed where the separating paths last ran together (|p - b(p)| <= divergence_fraction·r_b); the
// paths that separate within junction_merge_radii radii of that first separation leave at the same
// junction, so three or more daughters form one trifurcation (or higher) instead of a chain of
// bifurcations a fraction of a radius long (daughters parting later, two at a narrow angle, are
// merged after the junction correction when their junctions prove too close to be two:
// JunctionCorrectionOptions::min_separation_radii). The trunk of a group becomes a vessel, its daughter
// groups its children. Two paths that separate and run together again within cycle_max_radii radii
// enclose a tiny cycle (a hole in a segmentation, a kissing vessel); they are kept as one vessel and
// the cycle is reported. Vessels are oriented from the inlet; vessel 0 is the root and ids are
// breadth-first (renumber_breadth_first). Each vessel gets its arc length and its raw mean radius;
// the junction correction and the changepoint analysis refine them.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "graph/network.h"
#include "graph/polyline.h"

namespace hepaflow {

struct TreeBuildOptions {
  // A path has left another once farther from it than this fraction of the other's inscribed radius.
  double sphere_fraction = 1.0;
  // Two paths still run together while closer than this fraction of the inscribed radius; a junction
  // is placed where the separating paths last did.
  double divergence_fraction = 0.1;
  // Paths separating within this many radii (of the trunk at the junction) of the first separation
  // leave at one junction (trifurcations and higher).
  double junction_merge_radii = 1.0;
  // Two paths that separate and run together again within this many radii enclose a tiny cycle,
  // which is removed (they stay one vessel).
  double cycle_max_radii = 6.0;
  // No junction gets more daughters than this (0: no limit): the paths that leave last go on with the
  // reference path to a junction of their own. Not a key of its own: build_network sets it from
  // junction_max_daughters (JunctionCorrectionOptions), one limit for junctions traced and merged.
  int max_daughters = 4;

  template <class Fields>
  void fields(Fields& f) {
    f("sphere_fraction", sphere_fraction,
      "a centerline has left another once farther than this fraction of the other's inscribed radius");
    f("divergence_fraction", divergence_fraction,
      "centerlines closer than this fraction of the radius still run together (raw junction position)");
    f("junction_merge_radii", junction_merge_radii,
      "centerlines separating within this many radii of each other meet at one junction (trifurcations)");
    f("cycle_max_radii", cycle_max_radii,
      "centerlines that separate and rejoin within this many radii enclose a tiny cycle, which is removed");
  }
  void check() const;
};

struct BuiltTree {
  Network network;                    // breadth-first ids, vessel 0 the root
  std::vector<std::string> removals;  // one line per removed tiny cycle or duplicate path
};

// Builds the tree from `paths` (see paths_from_inlet). `file` names the source in errors.
BuiltTree build_tree(const std::vector<CenterlinePolyline>& paths, LengthUnit length_unit,
                     const TreeBuildOptions& options, const std::filesystem::path& file);

}  // namespace hepaflow
