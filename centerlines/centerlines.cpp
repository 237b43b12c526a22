#include "centerlines/centerlines.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <optional>
#include <string>
#include <utility>

#include "centerlines/endpoints.h"
#include "centerlines/flat_caps.h"
#include "centerlines/geometry.h"
#include "centerlines/paths.h"
#include "centerlines/trunk.h"
#include "pipeline/csv.h"
#include "pipeline/error.h"
#include "pipeline/format.h"
#include "pipeline/manifest.h"
#include "pipeline/options.h"
#include "pipeline/progress.h"

namespace hepaflow {
namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::string point_text(const Point3& p) {
  char text[96];
  std::snprintf(text, sizeof text, "(%.6g, %.6g, %.6g) mm", p[0], p[1], p[2]);
  return text;
}

// One end of the centerlines: a Voronoi vertex on the medial axis, and optionally a point beyond it
// (the centre of an open end) that the line is extended to.
struct End {
  int voronoi_idx = -1;
  bool has_extension = false;
  Point3 extension_mm{};
  double extension_radius_mm = 0.0;
  bool is_tip = false;  // a skeleton tip: the path ends at the centre of its closed end (closed_end)
};

// The medial-axis vertex that stands for a point: the inner pole of the surface vertex nearest to it
// (VMTK maps seeds the same way), or the nearest Voronoi vertex when that vertex has no pole.
int snap_to_axis(const TriangleMesh& mesh, const VoronoiGraph& graph, const Point3& point_mm) {
  const int pole = graph.pole_of_surface_vertex[nearest_surface_vertex(mesh, point_mm)];
  if (pole >= 0) return pole;
  int best = -1;
  double best_mm = std::numeric_limits<double>::infinity();
  for (std::size_t v = 0; v < graph.n_vertices(); ++v) {
    const double d = distance_mm(graph.positions_mm[v], point_mm);
    if (d < best_mm) {
      best_mm = d;
      best = static_cast<int>(v);
    }
  }
  return best;
}

End open_end(const OpenEnd& end, const VoronoiGraph& graph) {
  End result;
  result.voronoi_idx = graph.pole_of_surface_vertex[end.centre_vertex_idx];
  result.has_extension = true;
  result.extension_mm = end.centre_mm;
  result.extension_radius_mm = end.radius_mm;
  return result;
}

// Index of the vertex of `path` (from the inlet) where the centerline to a skeleton tip ends: the
// first whose sphere, widened by the coverage factor, reaches the tip. Past it the minimal path only
// runs from the axis into the corner of the cap, where the spheres shrink to nothing.
std::size_t trimmed_end(const VoronoiGraph& graph, const std::vector<int>& path, double coverage_radii) {
  const Point3& tip = graph.positions_mm[path.back()];
  for (std::size_t i = 0; i < path.size(); ++i) {
    if (distance_mm(graph.positions_mm[path[i]], tip) <= coverage_radii * graph.radius_mm[path[i]]) return i;
  }
  return path.size() - 1;
}

// Index of the vertex of `path` where the centerline to a skeleton tip ends when it is carried to the
// centre of the closed end. trimmed_end stops where a widened sphere reaches the tip, which on a rounded
// end is up to about a radius before the end's centre: a line ending there would make every terminal
// that much too short. Past the trimmed vertex the path keeps running along the axis with spheres of
// the vessel's own size as far as the centre of the end, then turns into a corner of the cap, where the
// spheres shrink (inside a ball of radius r, a point at distance t from the centre has an inscribed
// radius r - t). So the line continues while every sphere keeps closed_end_radius_fraction of the
// trimmed vertex's radius: it ends within (1 - closed_end_radius_fraction) r past the centre. A bump on
// the wall, whose trimmed vertex lies on the parent's axis, gains nothing: its spheres drop at once to
// the bump's size.
std::size_t closed_end(const VoronoiGraph& graph, const std::vector<int>& path,
                       const CenterlineOptions& options) {
  std::size_t end_idx = trimmed_end(graph, path, options.tip_coverage_radii);
  if (!options.append_end_points) return end_idx;
  const double min_radius_mm = options.closed_end_radius_fraction * graph.radius_mm[path[end_idx]];
  while (end_idx + 1 < path.size() && graph.radius_mm[path[end_idx + 1]] >= min_radius_mm) ++end_idx;
  return end_idx;
}

std::vector<Point3> read_outlet_points(const std::filesystem::path& file) {
  const CsvTable table = read_csv(file);
  const std::size_t x = table.column("x_mm", file);
  const std::size_t y = table.column("y_mm", file);
  const std::size_t z = table.column("z_mm", file);
  std::vector<Point3> points;
  for (const auto& row : table.rows) points.push_back({row[x], row[y], row[z]});
  return points;
}

// A place where centerlines may start or stop: an opening (boundary loop) or a skeleton tip.
struct Candidate {
  End end;
  Point3 position_mm{};    // the opening's centre, or where the line to the tip ends (closed_end)
  double radius_mm = 0.0;  // the opening's radius, or the inscribed radius there
  int inlet_vertex = -1;   // the Voronoi vertex where lines start if this is the inlet
  std::string name;
};

Candidate opening_candidate(const OpenEnd& opening, const VoronoiGraph& graph) {
  Candidate c;
  c.end = open_end(opening, graph);
  c.position_mm = opening.centre_mm;
  c.radius_mm = opening.radius_mm;
  c.inlet_vertex = c.end.voronoi_idx;
  c.name = "outlet at the opening centred " + point_text(opening.centre_mm);
  return c;
}

Candidate tip_candidate(const VoronoiGraph& graph, int tip, int closed_end_vertex) {
  Candidate c;
  c.end.voronoi_idx = tip;
  c.end.is_tip = true;
  c.position_mm = graph.positions_mm[static_cast<std::size_t>(closed_end_vertex)];
  c.radius_mm = graph.radius_mm[static_cast<std::size_t>(closed_end_vertex)];
  c.inlet_vertex = closed_end_vertex;
  c.name = "outlet at the skeleton tip " + point_text(graph.positions_mm[static_cast<std::size_t>(tip)]);
  return c;
}

// The skeleton tips reachable from `root`, as candidates (lines to them end at their closed ends).
// `root_end` is covered with the root (see skeleton_tips).
std::vector<Candidate> tip_candidates(const VoronoiGraph& graph, int root, const CenterlineOptions& options,
                                      const std::vector<int>& root_end = {}) {
  const TipOptions tip_options{options.tip_coverage_radii, options.tip_min_branch_radii};
  const PathTree tree = minimal_path_tree(graph, root);
  std::vector<Candidate> tips;
  for (int tip :
       skeleton_tips(graph, root, tip_options, std::numeric_limits<std::size_t>::max(), nullptr, root_end)) {
    const std::vector<int> path = backtrack(tree, tip);
    tips.push_back(tip_candidate(graph, tip, path[closed_end(graph, path, options)]));
  }
  return tips;
}

// Every end of a closed surface. The farthest tip from any root is an end of the skeleton; grown again
// from that end, the tips are all the other ends (an end near the first root would have been hidden by
// the root's coverage).
std::vector<Candidate> closed_surface_ends(const VoronoiGraph& graph, const CenterlineOptions& options,
                                           const std::filesystem::path& surface_file) {
  int widest = 0;
  for (std::size_t v = 1; v < graph.n_vertices(); ++v) {
    if (graph.radius_mm[v] > graph.radius_mm[static_cast<std::size_t>(widest)]) widest = static_cast<int>(v);
  }
  const TipOptions tip_options{options.tip_coverage_radii, options.tip_min_branch_radii};
  std::vector<std::vector<int>> first_branches;
  const std::vector<int> first_tips = skeleton_tips(graph, widest, tip_options, 1, &first_branches);
  require(!first_tips.empty(), surface_file, "surface",
          "has no skeleton tips: no end to start the centerlines from (is the surface inside-out or "
          "without any vessel-like part?)");
  const std::vector<int>& first_path = first_branches.front();
  const std::size_t first_end_idx = trimmed_end(graph, first_path, options.tip_coverage_radii);
  const int first_end = first_path[first_end_idx];
  std::vector<Candidate> ends{
      tip_candidate(graph, first_tips.front(), first_path[closed_end(graph, first_path, options)])};
  // The first tip's rounded end, beyond the new root, is covered: its other corners are no outlets.
  const std::vector<int> first_cap(first_path.begin() + static_cast<std::ptrdiff_t>(first_end_idx),
                                   first_path.end());
  for (Candidate& c : tip_candidates(graph, first_end, options, first_cap)) ends.push_back(std::move(c));
  return ends;
}

// Every end of a surface with openings: the openings, and the skeleton tips grown from the widest
// opening that lie in none of the openings' caps (a clipped vessel tree ends in both: cut branches
// and closed tips).
std::vector<Candidate> open_surface_ends(const CappedSurface& capped, const VoronoiGraph& graph,
                                         const CenterlineOptions& options) {
  std::vector<Candidate> ends;
  for (const OpenEnd& opening : capped.ends) ends.push_back(opening_candidate(opening, graph));
  const auto widest = std::max_element(ends.begin(), ends.end(), [](const Candidate& a, const Candidate& b) {
    return a.radius_mm < b.radius_mm;
  });
  if (widest->end.voronoi_idx < 0) return ends;
  const std::size_t n_openings = ends.size();
  for (Candidate& tip : tip_candidates(graph, widest->end.voronoi_idx, options)) {
    bool in_a_cap = false;
    for (std::size_t e = 0; e < n_openings; ++e) {
      in_a_cap =
          in_a_cap || distance_mm(graph.positions_mm[static_cast<std::size_t>(tip.end.voronoi_idx)],
                                  ends[e].position_mm) <= options.tip_coverage_radii * ends[e].radius_mm;
    }
    if (!in_a_cap) ends.push_back(std::move(tip));
  }
  return ends;
}

void warn(CenterlineResult& result, const std::string& text) {
  result.warnings.push_back(text);
  Progress::note("centerlines: warning: " + text);
}

// The length (mm) of the trunk that the lines from `ends[from]` to every other end share: a tree's
// inlet has one (the portal trunk), while a wide end that is no inlet (a stub where overlapping parts
// meet, a confluence's bulge) has lines parting at once, some going either way. Ends within two of its
// radii are its own cap's corners.
double shared_trunk_mm(const std::vector<Candidate>& ends, const VoronoiGraph& graph, std::size_t from) {
  const PathTree tree = minimal_path_tree(graph, ends[from].inlet_vertex);
  std::vector<int> passing(graph.n_vertices(), 0);
  std::vector<int> longest;
  int n_paths = 0;
  for (std::size_t e = 0; e < ends.size(); ++e) {
    if (e == from || distance_mm(ends[e].position_mm, ends[from].position_mm) < 2.0 * ends[from].radius_mm)
      continue;
    std::vector<int> path = backtrack(tree, ends[e].end.voronoi_idx);
    if (path.empty()) continue;
    ++n_paths;
    for (int v : path) ++passing[static_cast<std::size_t>(v)];
    if (path.size() > longest.size()) longest = std::move(path);
  }
  // The vertices that every path passes form one path from the root.
  double length_mm = 0.0;
  for (std::size_t i = 1; i < longest.size(); ++i) {
    if (passing[static_cast<std::size_t>(longest[i])] < n_paths) break;
    length_mm += distance_mm(graph.positions_mm[static_cast<std::size_t>(longest[i - 1])],
                             graph.positions_mm[static_cast<std::size_t>(longest[i])]);
  }
  return length_mm;
}

// The widest closed end, unless the lines from it share no trunk (less than one of its radii): a wide
// end that is no inlet (a stub where overlapping parts meet, a confluence's bulge). Then the widest of
// the ends at least half as wide that has one.
std::size_t end_with_a_trunk(const std::vector<Candidate>& ends, const VoronoiGraph& graph,
                             std::size_t widest, std::vector<std::string>& doubts) {
  constexpr double kWidthFraction = 0.5;
  constexpr std::size_t kMostCandidates = 4;  // each costs a minimal-path tree over the skeleton
  std::vector<std::size_t> order(ends.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return ends[a].radius_mm > ends[b].radius_mm; });
  // One candidate per end: the corners of one blunt end are several tips within two radii.
  std::vector<std::size_t> tried;
  for (const std::size_t e : order) {
    if (tried.size() == kMostCandidates || ends[e].radius_mm < kWidthFraction * ends[widest].radius_mm) break;
    const bool same_end = std::any_of(tried.begin(), tried.end(), [&](std::size_t t) {
      return distance_mm(ends[t].position_mm, ends[e].position_mm) < 2.0 * ends[t].radius_mm;
    });
    if (same_end) continue;
    tried.push_back(e);
    if (shared_trunk_mm(ends, graph, e) < ends[e].radius_mm) continue;
    if (ends[e].radius_mm < ends[widest].radius_mm) {
      const std::string text = "the widest end, at " + point_text(ends[widest].position_mm) +
                               ", has no trunk shared by the lines; the inlet is the end at " +
                               point_text(ends[e].position_mm) + " (give --inlet to choose)";
      doubts.push_back(text);
    }
    return e;
  }
  // No candidate has a trunk: the widest end is a guess (an atlas trunk that ends in the stubs of
  // its tributaries, a bulge where overlapping parts meet), and a tree grown from a wrong inlet is
  // wrong everywhere; the user is told so.
  doubts.push_back(
      "no end of this closed surface has a trunk that the lines to the other ends share; the "
      "inlet is the widest end, at " +
      point_text(ends[widest].position_mm) +
      ", which may not be the tree's inlet: give --inlet (or clip the structure to its organ)");
  return widest;
}

struct EndChoice {
  End inlet;
  std::vector<End> outlets;
  std::vector<std::string> names;
  PathTree from_inlet;  // minimal paths from the inlet's vertex
  // The inlet's own end taken as an outlet, should the inlet move to the trunk (move_inlet_to_trunk).
  End inlet_end_as_outlet;
  std::string inlet_end_name;
  // Why the automatic inlet may be wrong, warned unless the inlet moves to the trunk.
  std::vector<std::string> inlet_doubts;
};

// The index of the end that `better(candidate, best so far)` prefers, the first of equals.
template <class Better>
std::size_t best_end(const std::vector<Candidate>& ends, Better better) {
  std::size_t best_idx = 0;
  for (std::size_t e = 1; e < ends.size(); ++e) {
    if (better(ends[e], ends[best_idx])) best_idx = e;
  }
  return best_idx;
}

// The widest opening (the trunk where a clipped tree enters its organ), or on a closed surface the
// widest end that has a trunk (end_with_a_trunk).
std::size_t widest_inlet(const std::vector<Candidate>& ends, const CappedSurface& capped,
                         const VoronoiGraph& graph, std::vector<std::string>& doubts) {
  const std::size_t widest = best_end(ends, [](const Candidate& c, const Candidate& best) {
    const bool opening = !c.end.is_tip, best_opening = !best.end.is_tip;
    return opening != best_opening ? opening : c.radius_mm > best.radius_mm;
  });
  return capped.ends.empty() ? end_with_a_trunk(ends, graph, widest, doubts) : widest;
}

// The diagonal of the points' box, at least 10 mm: a point given for this surface (an --inlet seed, an
// --outlets point) farther than that from all of it is in another frame or of another case.
double extent_of(const std::vector<Point3>& points) {
  constexpr double kMinExtentMm = 10.0;
  Point3 lo = points.front(), hi = lo;
  for (const Point3& p : points) {
    for (std::size_t a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], p[a]);
      hi[a] = std::max(hi[a], p[a]);
    }
  }
  return std::max(distance_mm(lo, hi), kMinExtentMm);
}

// The end nearest the --inlet seed, with a warning when even that one is far from it. A seed farther
// from every end than the ends' own extent (the diagonal of their box, at least 10 mm) belongs to no
// end of this surface: another frame (RAS for LPS, cm for mm) or another case, refused.
std::size_t inlet_nearest_seed(const std::vector<Candidate>& ends, const Point3& seed,
                               const std::filesystem::path& surface_file, CenterlineResult& result) {
  const std::size_t nearest = best_end(ends, [&](const Candidate& c, const Candidate& best) {
    return distance_mm(c.position_mm, seed) < distance_mm(best.position_mm, seed);
  });
  const double snapped_mm = distance_mm(ends[nearest].position_mm, seed);
  std::vector<Point3> positions;
  positions.reserve(ends.size());
  for (const Candidate& c : ends) positions.push_back(c.position_mm);
  const double extent_mm = extent_of(positions);
  if (!(snapped_mm <= extent_mm)) {
    char text[256];
    std::snprintf(
        text, sizeof text,
        "the seed lies %.4g mm from the surface's nearest end, farther than the ends' own extent "
        "(%.4g mm): is it in another frame (RAS rather than LPS, cm rather than mm) or of another case?",
        snapped_mm, extent_mm);
    throw Error(surface_file, "--inlet " + point_text(seed), text);
  }
  if (snapped_mm > 2.0 * ends[nearest].radius_mm) {
    char text[256];
    std::snprintf(text, sizeof text, "the --inlet seed lies %.3g mm (%.2g radii) from the nearest end, at ",
                  snapped_mm, snapped_mm / ends[nearest].radius_mm);
    warn(result, text + point_text(ends[nearest].position_mm) + ", which is taken as the inlet");
  }
  return nearest;
}

std::size_t choose_inlet(const std::vector<Candidate>& ends, const CappedSurface& capped,
                         const VoronoiGraph& graph, const CenterlineOptions& options,
                         const std::filesystem::path& surface_file, std::vector<std::string>& doubts,
                         CenterlineResult& result) {
  if (options.inlet.empty()) return widest_inlet(ends, capped, graph, doubts);
  return inlet_nearest_seed(ends, Point3{options.inlet[0], options.inlet[1], options.inlet[2]}, surface_file,
                            result);
}

// The --outlets points, each on the medial axis. A point farther from the axis than the axis's own
// extent (the diagonal of its box, at least 10 mm) belongs to no branch of this surface: another frame
// or another case, refused naming the outlets file (as an --inlet seed is).
void add_outlets_from_file(EndChoice& choice, const std::filesystem::path& outlets_file,
                           const TriangleMesh& mesh, const VoronoiGraph& graph) {
  const std::vector<Point3> points = read_outlet_points(outlets_file);
  const double extent_mm = extent_of(graph.positions_mm);
  for (std::size_t i = 0; i < points.size(); ++i) {
    End end;
    end.voronoi_idx = snap_to_axis(mesh, graph, points[i]);
    const double snapped_mm =
        distance_mm(points[i], graph.positions_mm[static_cast<std::size_t>(end.voronoi_idx)]);
    if (!(snapped_mm <= extent_mm)) {
      throw Error(
          outlets_file, "outlet " + std::to_string(i) + " at " + point_text(points[i]),
          "lies " + format_number(snapped_mm) +
              " mm from the surface's medial axis, farther than the axis's own extent (" +
              format_number(extent_mm) +
              " mm): is it in another frame (RAS rather than LPS, cm rather than mm) or of another case?");
    }
    choice.outlets.push_back(end);
    choice.names.push_back("outlet " + std::to_string(i) + " at " + point_text(points[i]));
  }
}

// Arc length along `path`, mm.
double path_length_mm(const VoronoiGraph& graph, const std::vector<int>& path) {
  double length_mm = 0.0;
  for (std::size_t i = 1; i < path.size(); ++i) {
    length_mm += distance_mm(graph.positions_mm[static_cast<std::size_t>(path[i - 1])],
                             graph.positions_mm[static_cast<std::size_t>(path[i])]);
  }
  return length_mm;
}

// A skeleton tip within the inlet's own sphere reach is the far side of the inlet's cap, not a
// branch: a line to it would run backwards out of the inlet (a real branch is at least
// tip_min_branch_radii of its parent long). The reach is measured along the skeleton, since a
// hairpin's far leg may lie close by in space, and in space from the inlet's point, since a spur on
// a wide cap may reach far along the skeleton while ending on the cap itself.
class InletCap {
 public:
  InletCap(const Candidate& inlet_end, const EndChoice& choice, const VoronoiGraph& graph,
           const CenterlineOptions& options)
      : inlet_end_(inlet_end),
        from_inlet_(choice.from_inlet),
        graph_(graph),
        radius_mm_(std::max(inlet_end.radius_mm,
                            graph.radius_mm[static_cast<std::size_t>(choice.inlet.voronoi_idx)])),
        reach_mm_(options.tip_min_branch_radii *
                  graph.radius_mm[static_cast<std::size_t>(choice.inlet.voronoi_idx)]) {}

  // (An unreachable tip has no path: it is not on the cap, and is kept for the path search to name.)
  bool holds(const Candidate& c) const {
    if (!c.end.is_tip) return false;
    const std::vector<int> path = backtrack(from_inlet_, c.end.voronoi_idx);
    if (path.empty()) return false;
    return path_length_mm(graph_, path) < reach_mm_ ||
           distance_mm(c.position_mm, inlet_end_.position_mm) < 2.0 * radius_mm_;
  }

 private:
  const Candidate& inlet_end_;
  const PathTree& from_inlet_;
  const VoronoiGraph& graph_;
  double radius_mm_;
  double reach_mm_;
};

// The same end found twice: one vertex, or ends closer than the smaller one's radius.
bool found_before(const std::vector<const Candidate*>& kept, const Candidate& c) {
  return std::any_of(kept.begin(), kept.end(), [&](const Candidate* k) {
    return k->end.voronoi_idx == c.end.voronoi_idx ||
           distance_mm(k->position_mm, c.position_mm) < std::min(k->radius_mm, c.radius_mm);
  });
}

// Every end but the inlet, less those on the inlet's own cap, and none twice.
void add_outlets_from_ends(EndChoice& choice, const std::vector<Candidate>& ends, std::size_t inlet_idx,
                           const VoronoiGraph& graph, const CenterlineOptions& options) {
  const InletCap inlet_cap(ends[inlet_idx], choice, graph, options);
  std::size_t n_at_inlet = 0, n_twice = 0;
  std::vector<const Candidate*> kept;
  for (std::size_t e = 0; e < ends.size(); ++e) {
    if (e == inlet_idx) continue;
    if (inlet_cap.holds(ends[e])) {
      ++n_at_inlet;
    } else if (found_before(kept, ends[e])) {
      ++n_twice;
    } else {
      kept.push_back(&ends[e]);
    }
  }
  if (n_at_inlet > 0) {
    Progress::note("centerlines: " + std::to_string(n_at_inlet) +
                   " skeleton tip(s) on the inlet's own cap left out (within two inlet radii of it)");
  }
  if (n_twice > 0)
    Progress::note("centerlines: " + std::to_string(n_twice) + " end(s) found twice counted once");
  for (const Candidate* c : kept) {
    choice.outlets.push_back(c->end);
    choice.names.push_back(c->name);
  }
}

// The inlet and the outlets. The inlet is the end nearest the --inlet seed, or without one the widest
// opening (the trunk where a clipped tree enters its organ) or, on a closed surface, the widest end.
// Outlets are the other ends (or the --outlets points), less those that are the inlet's own cap: no
// outlet within tip_min_branch_radii of the inlet's radius along the skeleton, or within two inlet
// radii of the inlet in space, and none twice.
EndChoice choose_ends(const CappedSurface& capped, const VoronoiGraph& graph,
                      const CenterlineOptions& options, const std::filesystem::path& surface_file,
                      CenterlineResult& result) {
  const std::vector<Candidate> ends = capped.ends.empty() ? closed_surface_ends(graph, options, surface_file)
                                                          : open_surface_ends(capped, graph, options);
  result.n_closed_ends = static_cast<std::size_t>(
      std::count_if(ends.begin(), ends.end(), [](const Candidate& c) { return c.end.is_tip; }));
  EndChoice choice;
  const std::size_t inlet_idx =
      choose_inlet(ends, capped, graph, options, surface_file, choice.inlet_doubts, result);
  const Candidate& inlet_end = ends[inlet_idx];
  choice.inlet = inlet_end.end;
  choice.inlet_end_as_outlet = inlet_end.end;
  choice.inlet_end_name = "outlet at the first inlet's end, " + point_text(inlet_end.position_mm);
  if (inlet_end.end.is_tip) choice.inlet.voronoi_idx = inlet_end.inlet_vertex;
  require(choice.inlet.voronoi_idx >= 0, surface_file, "inlet at " + point_text(inlet_end.position_mm),
          "has no inner Voronoi vertex (is the opening degenerate?)");
  choice.from_inlet = minimal_path_tree(graph, choice.inlet.voronoi_idx);
  if (!options.outlets.empty()) {
    add_outlets_from_file(choice, options.outlets, capped.mesh, graph);
  } else {
    add_outlets_from_ends(choice, ends, inlet_idx, graph, options);
  }
  return choice;
}

// The surface with its open ends capped, after taking its flat caps away when they count as openings.
CappedSurface capped_surface(const TriangleMesh& surface, const CenterlineOptions& options,
                             const std::filesystem::path& surface_file, CenterlineResult& result) {
  return cap_open_ends(
      options.flat_caps_as_openings ? open_flat_caps(surface, FlatCapOptions{}, result.n_flat_caps) : surface,
      surface_file);
}

void require_outlets(const EndChoice& ends, const std::filesystem::path& surface_file) {
  require(!ends.outlets.empty(), surface_file, "surface", "has no outlet besides the inlet");
  for (std::size_t o = 0; o < ends.outlets.size(); ++o) {
    require(ends.outlets[o].voronoi_idx >= 0, surface_file, ends.names[o], "has no inner Voronoi vertex");
    require(ends.outlets[o].voronoi_idx != ends.inlet.voronoi_idx, surface_file, ends.names[o],
            "is at the inlet (the same point of the medial axis)");
  }
}

// The minimal paths from the inlet to every outlet that stay inside the surface.
std::vector<std::vector<int>> paths_inside(const VoronoiGraph& graph, const SurfaceQueries& queries,
                                           const EndChoice& ends) {
  std::vector<int> targets;
  targets.reserve(ends.outlets.size());
  for (const End& end : ends.outlets) targets.push_back(end.voronoi_idx);
  const auto leaves_surface = [&](int a, int b) {
    return queries.segment_crosses(graph.positions_mm[a], graph.positions_mm[b]);
  };
  return minimal_paths_inside(graph, ends.inlet.voronoi_idx, targets, leaves_surface, &ends.from_inlet);
}

// Whether the trunk decides the inlet: only when nothing else did (no --inlet, no --outlets, and no
// openings, whose widest is where a clipped tree enters its organ).
bool inlet_may_move_to_trunk(const CenterlineOptions& options, const CappedSurface& capped) {
  return options.inlet_at_trunk && options.inlet.empty() && options.outlets.empty() && capped.ends.empty();
}

// Whether the line to `outlet` along `path` (from the new inlet) belongs to the tree the trunk leads
// to: it runs through the trunk's middle, and it does not end on the new inlet's own cap (within two
// inlet radii of it, or shorter than a branch may be: the InletCap rule, for an inlet inside the lumen).
bool runs_up_the_trunk(const End& outlet, const std::vector<int>& path, const VoronoiGraph& graph,
                       const TrunkInlet& trunk, const CenterlineOptions& options) {
  const auto position = [&](int v) -> const Point3& {
    return graph.positions_mm[static_cast<std::size_t>(v)];
  };
  const bool through_middle = std::any_of(path.begin(), path.end(), [&](int v) {
    return distance_mm(position(v), trunk.trunk_middle_mm) <= trunk.trunk_radius_mm;
  });
  if (!through_middle) return false;
  const std::size_t last = outlet.is_tip ? closed_end(graph, path, options) : path.size() - 1;
  const std::vector<int> line(path.begin(), path.begin() + static_cast<std::ptrdiff_t>(last) + 1);
  const double inlet_radius_mm = graph.radius_mm[static_cast<std::size_t>(path.front())];
  return path_length_mm(graph, line) >= options.tip_min_branch_radii * inlet_radius_mm &&
         distance_mm(position(path[last]), position(path.front())) >= 2.0 * inlet_radius_mm;
}

// Removes the outlets whose line from the new inlet does not run up the trunk; returns how many.
std::size_t leave_out_ends_off_the_trunk(EndChoice& ends, std::vector<std::vector<int>>& paths,
                                         const VoronoiGraph& graph, const TrunkInlet& trunk,
                                         const CenterlineOptions& options) {
  std::size_t n_kept = 0;
  for (std::size_t o = 0; o < paths.size(); ++o) {
    // (An unreachable end stays, for the error that names it.)
    if (!paths[o].empty() && !runs_up_the_trunk(ends.outlets[o], paths[o], graph, trunk, options)) continue;
    if (n_kept != o) {  // (a self-move would empty them)
      ends.outlets[n_kept] = ends.outlets[o];
      ends.names[n_kept] = std::move(ends.names[o]);
      paths[n_kept] = std::move(paths[o]);
    }
    ++n_kept;
  }
  const std::size_t n_removed = paths.size() - n_kept;
  ends.outlets.resize(n_kept);
  ends.names.resize(n_kept);
  paths.resize(n_kept);
  return n_removed;
}

// Moves the inlet to the end of the trunk that faces the smaller part of the tree (trunk.h), when it
// is not there, leaving out the ends beyond it and recomputing the paths. Returns whether it moved.
bool move_inlet_to_trunk(EndChoice& ends, std::vector<std::vector<int>>& paths, const VoronoiGraph& graph,
                         const SurfaceQueries& queries, const CenterlineOptions& options,
                         const std::filesystem::path& surface_file, CenterlineResult& result) {
  std::vector<int> line_end(paths.size(), -1);
  for (std::size_t o = 0; o < paths.size(); ++o) {
    if (paths[o].empty()) continue;
    line_end[o] = ends.outlets[o].is_tip ? paths[o][closed_end(graph, paths[o], options)] : paths[o].back();
  }
  const TrunkOptions trunk_options{options.tip_min_branch_radii, options.max_tributary_share};
  const TrunkInlet trunk = trunk_inlet(graph, paths, line_end, trunk_options);
  if (!trunk.moves) return false;

  EndChoice moved;
  moved.inlet.voronoi_idx = trunk.inlet_vertex;
  const auto keep = [&](const End& end, const std::string& name) {
    if (end.voronoi_idx == trunk.inlet_vertex) return;
    moved.outlets.push_back(end);
    moved.names.push_back(name);
  };
  for (std::size_t o = 0; o < ends.outlets.size(); ++o) {
    if (std::find(trunk.left_out.begin(), trunk.left_out.end(), o) == trunk.left_out.end())
      keep(ends.outlets[o], ends.names[o]);
  }
  if (trunk.first_inlet_is_outlet) keep(ends.inlet_end_as_outlet, ends.inlet_end_name);
  moved.from_inlet = minimal_path_tree(graph, trunk.inlet_vertex);

  ends = std::move(moved);
  paths = paths_inside(graph, queries, ends);
  // The minimal paths from the new inlet may take other ways than those from the first; an end whose
  // line does not run up the trunk lies on the inlet's side after all, and is left out too.
  const std::size_t n_left_out =
      trunk.left_out.size() + leave_out_ends_off_the_trunk(ends, paths, graph, trunk, options);
  require_outlets(ends, surface_file);

  char text[512];
  std::snprintf(text, sizeof text,
                "the inlet is the end of the widest vessel (radius %.3g mm, %.3g mm long) that faces the "
                "smaller part of the tree, at %s; %zu end(s) beyond it (%.3g mm of line, %.2g%% of all) are "
                "left out as the trunk's tributaries%s (give --inlet to choose, or --inlet-at-trunk=false)",
                trunk.trunk_radius_mm, trunk.trunk_length_mm,
                point_text(graph.positions_mm[static_cast<std::size_t>(trunk.inlet_vertex)]).c_str(),
                n_left_out, trunk.left_out_length_mm,
                100.0 * trunk.left_out_length_mm / trunk.total_length_mm,
                trunk.first_inlet_is_outlet ? ", and the first inlet's end is an outlet" : "");
  warn(result, text);
  return true;
}

// The points and radii of a line along `path` up to its vertex `last`, carried to the centres of
// open ends (append_end_points).
Polyline raw_line(const VoronoiGraph& graph, const std::vector<int>& path, std::size_t last, const End& inlet,
                  const End& outlet, const CenterlineOptions& options) {
  Polyline raw;
  if (inlet.has_extension && options.append_end_points) {
    raw.points_mm.push_back(inlet.extension_mm);
    raw.radius_mm.push_back(inlet.extension_radius_mm);
  }
  for (std::size_t i = 0; i <= last; ++i) {
    raw.points_mm.push_back(graph.positions_mm[path[i]]);
    raw.radius_mm.push_back(graph.radius_mm[path[i]]);
  }
  if (outlet.has_extension && options.append_end_points) {
    raw.points_mm.push_back(outlet.extension_mm);
    raw.radius_mm.push_back(outlet.extension_radius_mm);
  }
  return raw;
}

// Resampled and smoothed, with the radii from the wall when asked.
Polyline finished_line(const Polyline& raw, const CenterlineOptions& options, const SurfaceQueries& queries) {
  Polyline line = smooth_polyline(resample_polyline(raw, options.step_mm), options.smoothing_radii);
  if (options.radius_from_surface) {
    for (std::size_t i = 0; i < line.size(); ++i)
      line.radius_mm[i] = queries.distance_to_wall_mm(line.points_mm[i]);
  }
  return line;
}

// One centerline per outlet along its path, into `result`.
void add_centerlines(CenterlineResult& result, const VoronoiGraph& graph, const SurfaceQueries& queries,
                     const EndChoice& ends, const std::vector<std::vector<int>>& paths,
                     const CenterlineOptions& options, const std::filesystem::path& surface_file) {
  const End& inlet = ends.inlet;
  result.inlet_mm = inlet.has_extension && options.append_end_points ? inlet.extension_mm
                                                                     : graph.positions_mm[inlet.voronoi_idx];
  Progress progress("centerlines", ends.outlets.size());
  for (std::size_t o = 0; o < ends.outlets.size(); ++o) {
    const std::vector<int>& path = paths[o];
    require(!path.empty(), surface_file, ends.names[o],
            "cannot be reached from the inlet without crossing the wall (is it in another part of the "
            "surface, or outside it?)");
    const End& outlet = ends.outlets[o];
    const std::size_t last = outlet.is_tip ? closed_end(graph, path, options) : path.size() - 1;
    Centerline centerline;
    centerline.outlet_idx = static_cast<int>(o);
    centerline.line = finished_line(raw_line(graph, path, last, inlet, outlet, options), options, queries);
    result.outlets_mm.push_back(centerline.line.points_mm.back());
    result.centerlines.push_back(std::move(centerline));
    progress.advance();
  }
}
}  // namespace

void CenterlineOptions::check() const {
  require_option(inlet.empty() || inlet.size() == 3, "inlet",
                 "needs three numbers x,y,z (mm), got " + std::to_string(inlet.size()));
  for (double c : inlet)
    require_option(std::isfinite(c), "inlet", "has a coordinate that is not a finite number");
  require_option(std::isfinite(step_mm) && step_mm > 0.0, "step_mm", "must be positive");
  require_option(std::isfinite(smoothing_radii) && smoothing_radii >= 0.0, "smoothing_radii",
                 "must be 0 or more");
  require_option(std::isfinite(tip_coverage_radii) && tip_coverage_radii > 1.0, "tip_coverage_radii",
                 "must exceed 1 (a vessel's skeleton lies within one radius of its axis)");
  require_option(std::isfinite(tip_min_branch_radii) && tip_min_branch_radii >= tip_coverage_radii,
                 "tip_min_branch_radii", "must be at least {tip_coverage_radii}");
  require_option(std::isfinite(closed_end_radius_fraction) && closed_end_radius_fraction > 0.0 &&
                     closed_end_radius_fraction <= 1.0,
                 "closed_end_radius_fraction", "must be in (0, 1]");
  require_option(
      std::isfinite(max_tributary_share) && max_tributary_share >= 0.0 && max_tributary_share < 1.0,
      "max_tributary_share", "must be in [0, 1)");
}

CenterlineResult compute_centerlines(const TriangleMesh& surface, const CenterlineOptions& options,
                                     const std::filesystem::path& surface_file) {
  options.check();
  CenterlineResult result;
  auto start = std::chrono::steady_clock::now();
  const CappedSurface capped = capped_surface(surface, options, surface_file, result);
  require_enclosed_volume(capped.mesh, surface_file);
  result.n_open_ends = capped.ends.size();
  const SurfaceQueries queries(capped.mesh, capped.n_wall_triangles);
  result.timings.surface_s = seconds_since(start);

  const VoronoiGraph graph =
      build_voronoi_graph(capped.mesh, queries, &result.timings.voronoi, options.exact_inside_test);
  require(graph.n_vertices() > 0, surface_file, "surface",
          "has no inside: no Delaunay tetrahedron has its circumcentre inside it (is it closed?)");
  result.n_voronoi_vertices = graph.n_vertices();
  result.n_voronoi_edges = graph.n_edges();

  start = std::chrono::steady_clock::now();
  EndChoice ends = choose_ends(capped, graph, options, surface_file, result);
  require_outlets(ends, surface_file);
  result.timings.endpoints_s = seconds_since(start);

  start = std::chrono::steady_clock::now();
  std::vector<std::vector<int>> paths = paths_inside(graph, queries, ends);
  const bool moved = inlet_may_move_to_trunk(options, capped) &&
                     move_inlet_to_trunk(ends, paths, graph, queries, options, surface_file, result);
  if (!moved) {
    for (const std::string& doubt : ends.inlet_doubts) warn(result, doubt);
  }
  result.timings.paths_s = seconds_since(start);

  start = std::chrono::steady_clock::now();
  add_centerlines(result, graph, queries, ends, paths, options, surface_file);
  result.timings.resample_s = seconds_since(start);
  return result;
}

TriangleMesh read_centerline_surface(const std::filesystem::path& file, const ImportOptions& options) {
  return import_surface(file, options, /*allow_open=*/true);
}

void run_centerlines(const std::filesystem::path& surface_file, const std::filesystem::path& output_file,
                     const CenterlineOptions& options, const ImportOptions& import_options) {
  options.check();
  import_options.check();
  const auto start = std::chrono::steady_clock::now();
  const TriangleMesh surface = read_centerline_surface(surface_file, import_options);
  const CenterlineResult result = compute_centerlines(surface, options, surface_file);
  write_centerlines_vtp(output_file, result);
  std::fprintf(stderr,
               "centerlines: %zu centerlines from %zu triangles (%zu open ends, %zu of them flat caps); %zu "
               "Voronoi vertices; "
               "Delaunay %.2f s, Voronoi %.2f s, graph %.2f s, paths %.2f s -> %s\n",
               result.centerlines.size(), surface.triangles.size(), result.n_open_ends, result.n_flat_caps,
               result.n_voronoi_vertices, result.timings.voronoi.delaunay_s,
               result.timings.voronoi.classify_s, result.timings.voronoi.graph_s, result.timings.paths_s,
               output_file.c_str());

  StageRecord record;
  record.stage = "centerlines";
  record.options = options_to_json(options);
  record.options["import"] = options_to_json(import_options);
  std::vector<std::filesystem::path> inputs{surface_file};
  if (!options.outlets.empty()) inputs.push_back(options.outlets);
  record.input_sha256 = hash_inputs(inputs);
  record.outputs.push_back(output_file.filename().string());
  record.wall_time_s = seconds_since(start);
  const std::filesystem::path folder =
      output_file.parent_path().empty() ? std::filesystem::path(".") : output_file.parent_path();
  record_standalone_stage(folder, std::move(record));
}

}  // namespace hepaflow
