// Where a tree's trunk ends: the automatic inlet of a closed surface checked against the widest vessel.
//
// A closed surface says nothing about which end is the inlet, and the widest end is often none: an
// atlas portal vein whose trunk ends in the stubs of the splenic and mesenteric veins has its widest
// "end" in the bulge where its parts meet, and a tree grown from there is wrong everywhere. The trunk
// itself is easy to see once lines exist: it is the widest vessel, and the inlet lies at the end of it
// that faces the smaller part of the tree. The lines from the first inlet are split into the segments
// between their branch points, the widest segment long enough to be a vessel is the trunk, and the
// side of it that holds less of the lines' length is where the tree is entered from.
#pragma once

#include <cstddef>
#include <vector>

#include "centerlines/geometry.h"
#include "centerlines/voronoi.h"

namespace hepaflow {

// A run of path vertices between two branch points (or a branch point and a path's end).
struct PathSegment {
  std::vector<int> vertices;  // Voronoi vertices, the branch point it leaves from first
  int parent = -1;            // index of the segment it leaves from; -1 for those leaving the source
  double length_mm = 0.0;
  double radius_mm = 0.0;          // median inscribed radius of its vertices past the first
  std::vector<std::size_t> paths;  // indices of the paths that run through it
};

// The segments of minimal paths that all start at the same vertex and share their common prefixes
// (as paths from one minimal-path tree do). A path that meets another again after parting keeps its
// own vertices from there on.
std::vector<PathSegment> path_segments(const VoronoiGraph& graph, const std::vector<std::vector<int>>& paths);

struct TrunkOptions {
  double min_length_radii = 2.0;     // a segment shorter than this many of its radii is no vessel
  double max_tributary_share = 0.2;  // most of the lines' length that may lie beyond the trunk's inlet end
};

struct TrunkInlet {
  bool moves = false;            // false: the inlet already lies at the trunk's end (or no side is small)
  int inlet_vertex = -1;         // where the lines start instead
  double trunk_radius_mm = 0.0;  // the trunk: the widest segment
  double trunk_length_mm = 0.0;
  Point3 trunk_middle_mm{};  // its middle vertex: every line from the new inlet runs through it
  // The paths (by index) that lead away from the trunk on the inlet's side: the trunk's tributaries,
  // to be left out. When the inlet moves to the far end of a trunk that ends in a tip, its path.
  std::vector<std::size_t> left_out;
  double left_out_length_mm = 0.0;     // line length on the inlet's side beyond the trunk
  double total_length_mm = 0.0;        // line length of all the segments
  bool first_inlet_is_outlet = false;  // the first inlet lies on the kept side: its end becomes an outlet
};

// The end of the trunk that faces the smaller part of the tree, for `paths` (from one source). The
// inlet moves there when that part holds at most max_tributary_share of the length; it also moves to
// the tip of a trunk that ends in one (nothing lies beyond it). `tip_vertex` gives for each path the
// vertex where its line ends (a tip's closed end).
TrunkInlet trunk_inlet(const VoronoiGraph& graph, const std::vector<std::vector<int>>& paths,
                       const std::vector<int>& tip_vertex, const TrunkOptions& options);

}  // namespace hepaflow
