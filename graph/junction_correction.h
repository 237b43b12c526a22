// Junction correction (after Bartolo, Taylor-LaPole et al. 2024, "Computational framework for the
// generation of one-dimensional vascular models accounting for uncertainty in networks extracted from
// medical images", arXiv:2309.08779; the paper's "junction correction algorithm").
//
// Centerlines meet where they start to diverge, inside the parent's lumen: paths to different
// outlets cut the corner of a junction's bulb, so the raw junction lies upstream of the branch point
// and the first stretch of each daughter runs through lumen that belongs to the parent. The
// correction moves the junction to the centre of the ostium, where the vessels' own axes meet:
//   1. every daughter's ostium O_d is its first centerline point outside the inscribed spheres of all
//      its siblings (|O_d - e(O_d)| > f·r_e for every sibling e, e(p) the nearest point of e); what
//      lies before it is shared lumen, not the daughter's own;
//   2. each daughter's axis is the tangent at O_d of a least-squares quadratic through its points
//      from O_d over axis_window_radii of its radius, the parent's the tangent at the end of a
//      quadratic over axis_window_radii of its radius ending one radius before the raw junction
//      (nearer, its centerline is the bulb's medial line, bent towards a daughter);
//   3. the corrected junction J is the point nearest to all these axes,
//        J = argmin_x sum_i |(I - t_i t_i^T)(x - c_i)|^2 + w |x - C|^2,
//      c_i a point and t_i the direction of axis i, C = mean_d O_d the centre of the ostia and w a
//      small weight that decides only where the axes are near-parallel (a narrow fork). When J does
//      not lie upstream of every ostium along its daughter's axis, C is used.
// The parent is extended from the raw junction to J (or cut back to it, by at most
// max_daughter_fraction of its length, where the centerlines ran together past it), and each daughter
// is re-cut to start at J and continue from O_d, so that the shared lumen is counted once.
//
// Why the axes and not the ostia's centre C itself: the ostia are where the daughters have left each
// other, about r/sin(θ) past the branch point for daughters a full angle θ apart, so C lies about a
// daughter radius downstream of the branch point, which shortens every daughter and lengthens every
// parent by that much -- 10-20% of vessels only 5-10 radii long. A vessel's length in the network is
// the arc between branch points, as in the phantom's truth (phantom/tree_generator.h): the junction is
// a point node of the 1D model where the vessels' axes meet. Straight axes meet at the branch point
// exactly; an axis curving with curvature κ misses it by about κ(d + w r)^2/2 for an ostium d past the
// branch point.
//
// Junctions too close to be two. The tree is split where centerlines leave each other's spheres
// (tree_builder.h), and daughters that leave more than TreeBuildOptions::junction_merge_radii after
// the first do not join its junction: at a trifurcation whose two daughters part at a narrow angle,
// those two leave a radius or more after the third (sin of their angle sets where they part), and the
// trifurcation is traced as two bifurcations with a short vessel between them. Their corrected
// junctions, where the vessels' axes meet, tell the two apart: the daughters' axes of both meet at the
// one branch point, so the corrected junctions lie together, while a real vessel separates them by its
// length. A corrected junction is determined to about half a daughter radius (the shared lumen of a
// junction is a region a radius long), so two estimates of one branch point lie within about one
// radius of each other, while a vessel between two real junctions is several radii long: a vessel
// whose corrected junctions are closer than min_separation_radii of its own radius is not resolved
// as a vessel, and its daughters leave its parent's junction. The merged junction is corrected again
// from the centerlines as traced, with all its daughters' axes (the phantom's root trifurcations in
// tests/graph/test_graph_pipeline_phantom.cpp are merged this way).
//
// A daughter that runs inside its siblings for more than max_daughter_fraction of its length (a
// narrow fork of near-parallel vessels) has its ostium placed there instead, so that no daughter
// shrinks to a stub a 1D solver cannot use. Lengths follow from the re-cut points (arc length); radii
// are measured afterwards (changepoints.h). Units are those of the network.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "graph/network.h"

namespace hepaflow {

struct JunctionCorrectionOptions {
  // A daughter has left a sibling once farther from it than this fraction of the sibling's radius.
  double sphere_fraction = 1.0;
  // A daughter gives at most this fraction of its length to the parent.
  double max_daughter_fraction = 0.5;
  // The axes that meet at the branch point are fitted over this many radii: a daughter's from its
  // ostium on, the parent's up to one radius before where the centerlines diverged.
  double axis_window_radii = 3.0;
  // A vessel between two junctions whose corrected positions are closer than this many of its radii
  // is no vessel: the two are one junction (0: never merge). 1: two estimates of one branch point, each
  // good to half a radius, lie within a radius of each other.
  double min_separation_radii = 1.0;
  // Close junctions are not merged into one of more daughters than this (0: no limit). 4: a vascular
  // junction splits in two, now and then in three or four; what has more is branches parting in turn
  // that a thick slice or a bulb brought close together, and it stays a short chain of junctions.
  // build_network also gives it to the tree builder (TreeBuildOptions::max_daughters), which traces
  // no junction of more.
  int max_daughters = 4;

  template <class Fields>
  void fields(Fields& f) {
    f("ostium_sphere_fraction", sphere_fraction,
      "a daughter's ostium is where it is farther than this fraction of each sibling's radius from it");
    f("ostium_max_daughter_fraction", max_daughter_fraction,
      "a daughter gives at most this fraction of its length to its parent at a corrected junction");
    f("junction_axis_radii", axis_window_radii,
      "the vessel axes that meet at a corrected junction are fitted over this many radii");
    f("junction_min_separation_radii", min_separation_radii,
      "corrected junctions closer than this many radii of the vessel between them are one junction (0: "
      "never)");
    f("junction_max_daughters", max_daughters,
      "no junction gets more daughters than this, as traced or by merging close ones (0: no limit)");
  }
  void check() const;
};

struct JunctionShift {
  int parent_id = 0;                           // the vessel ending at the junction
  std::array<double, 3> raw_position{};        // where the centerlines started to diverge
  std::array<double, 3> corrected_position{};  // where the axes meet (or the ostia's centre)
  double shift = 0.0;                          // distance between the two, in the network's unit
};

// Corrects every junction of `network` (vessels with two or more children), root first. Vessels
// need their centerline points (at least two each); lengths are set to the new arc lengths.
std::vector<JunctionShift> correct_junctions(Network& network, const JunctionCorrectionOptions& options);

struct CorrectedJunctions {
  std::vector<JunctionShift> shifts;
  std::vector<std::string> merges;  // one line per vessel folded into its parent's junction
};

// Corrects every junction of `network` (as traced, its radii measured), first merging the junctions
// that are too close to be two (min_separation_radii): the correction is tried, the vessels whose
// corrected junctions lie closer than min_separation_radii of their radius are folded into their
// parents' junctions in the traced tree (with_vessels_collapsed, tree_edit.h), and this repeats until
// none is left. Ids are breadth-first afterwards.
CorrectedJunctions correct_and_merge_junctions(Network& network, const JunctionCorrectionOptions& options);

}  // namespace hepaflow
