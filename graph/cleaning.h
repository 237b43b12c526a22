// Cleaning of a vessel tree built from centerlines. Surface bumps and segmentation noise make
// centerline tools trace short spurious branches; a terminal vessel whose lumen reaches less than
// min_terminal_length_radii times its parent's radius from the junction is one of those and is removed.
// Its reach is its traced length plus the radius of its last inscribed sphere: a centerline ends at the
// centre of that sphere, and the lumen it shows extends the sphere's radius farther. A spur into a bump
// ends on the wall, where the sphere has shrunk to nothing, so its reach is its length; a real vessel
// whose centerline stops short of its closed end (the centerline stage stops its lines where a sphere,
// widened by the tip coverage, reaches the skeleton's tip, up to about a radius before the cap's
// centre, with the sphere still at the vessel's radius) is credited with the lumen that sphere covers.
// A terminal must also have a lumen of its own: its centerline must get outside the lumen of every
// other vessel (the union of their inscribed spheres) by min_exit_radii of its local radius. Thick CT
// slices make two kinds of false terminals that the length rule cannot see, because they are long
// enough: a vessel lying within one slab becomes a flat ribbon whose medial axis is a sheet, traced as
// two or three parallel lines inside one lumen; and a slab's corner beside a junction, or a blunt end
// just past one, traced as a line that never leaves its parent's lumen. A real daughter's centerline
// leaves its parent's lumen where it leaves the parent's wall. Of two terminals inside each other's
// lumen the one that gets least far out is removed first, and the other is judged again without it, so
// that one of the pair stays.
// The parent is then left with a single daughter and the two are merged into one vessel, whose radii
// are measured again. This repeats until no such branch is left. (Tiny cycles are removed while the
// tree is built, tree_builder.h.) Every removal is reported, naming where it was, its length and the
// threshold.
#pragma once

#include <string>
#include <vector>

#include "graph/changepoints.h"
#include "graph/network.h"

namespace hepaflow {

struct CleaningOptions {
  // A terminal vessel shorter than this many parent radii is spurious and removed (0: keep all).
  // 1.5: a spur into a bump reaches from the parent's axis to its wall, about 1 parent radius plus
  // the bump's height, while a real short daughter (one of two siblings that part late) reaches
  // close to 2 parent radii; the centerline stage already refuses branches under 2 junction radii at
  // closed ends (TipOptions::min_branch_radii).
  double min_terminal_length_radii = 1.5;
  // A terminal vessel whose centerline gets less than this many of its local radii outside every
  // other vessel's lumen is spurious and removed (−1: keep all). 0.25: a real daughter's centerline
  // runs on outside its parent's lumen by its whole length less a radius or so; a line inside another
  // vessel's lumen pokes out of it by no more than the spheres' own wobble on a staircase wall, which
  // on the thick-slice label maps measured stays within a quarter of the radius (0 counts only lines
  // wholly inside).
  double min_exit_radii = 0.25;

  template <class Fields>
  void fields(Fields& f) {
    f("min_terminal_length_radii", min_terminal_length_radii,
      "terminal vessels shorter than this many parent radii are spurious and removed (0 keeps all)");
    f("min_exit_radii", min_exit_radii,
      "terminal vessels whose centerline gets less than this many of its local radii outside every other "
      "vessel's lumen are spurious and removed (-1 keeps all)");
  }
  void check() const;
  static CleaningOptions keep_all() { return {.min_terminal_length_radii = 0.0, .min_exit_radii = -1.0}; }
};

// Removes the spurious terminal vessels of `network` (measured: lengths and radii set) and merges
// the vessels left in series, measuring merged vessels with `radius_options`. Returns one line per
// removal. Ids are renumbered breadth-first afterwards.
std::vector<std::string> clean_network(Network& network, const CleaningOptions& options,
                                       const ChangepointOptions& radius_options);

}  // namespace hepaflow
