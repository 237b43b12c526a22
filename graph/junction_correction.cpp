#include "graph/junction_correction.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <deque>
#include <set>
#include <sstream>

#include "graph/polyline.h"
#include "graph/tree_edit.h"
#include "pipeline/error.h"
#include "pipeline/options.h"

namespace hepaflow {
namespace {

// Index of the first point of `daughter` outside the spheres of every sibling, searched no further
// than `max_fraction` of its length (where it is placed when the daughter has not left by then).
std::size_t ostium_idx(const CenterlinePolyline& daughter,
                       const std::vector<const CenterlinePolyline*>& siblings, double fraction,
                       double max_fraction) {
  const std::vector<double> arc = cumulative_arc_length(daughter);
  const std::size_t last_idx = index_at_arc(arc, max_fraction * arc.back());
  std::vector<std::vector<double>> sibling_arcs;
  sibling_arcs.reserve(siblings.size());
  for (const CenterlinePolyline* sibling : siblings) sibling_arcs.push_back(cumulative_arc_length(*sibling));
  for (std::size_t k = 0; k < last_idx; ++k) {
    const Eigen::Vector3d p = position_of(daughter[k]);
    bool outside_all = true;
    for (std::size_t e = 0; e < siblings.size() && outside_all; ++e) {
      // Only the part of the sibling a sphere's reach beyond this arc can contain p: searching it
      // all would cost the sibling's whole length for every point.
      const double reach = arc[k] + 2.0 * (daughter[k].radius + siblings[e]->front().radius);
      const std::size_t end_idx = index_at_arc(sibling_arcs[e], reach);
      const NearestOnPolyline nearest = nearest_on_polyline(slice(*siblings[e], 0, end_idx), p);
      if (nearest.distance <= fraction * nearest.radius) outside_all = false;
    }
    if (outside_all) return k;
  }
  return last_idx;
}

struct AxisLine {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();       // the fitted axis at the anchor point
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  // its unit tangent there, along the points
};

// The tangent line at point `anchor_idx` (= begin_idx or end_idx) of the axis through the points
// [begin_idx, end_idx] of `line`: a least-squares quadratic p(s) = a + b·s + c·s², s the arc length
// from the anchor, gives the point a and the direction b. A quadratic, not a straight line, because
// the vessels bend: a chord's direction is that of the window's middle, and extrapolated back over a
// few radii it misses the branch point by about κ·w²/2 for a window w; the tangent at the anchor
// misses it by κ·d²/2 over the distance d from the anchor alone.
AxisLine fit_axis(const CenterlinePolyline& line, std::size_t begin_idx, std::size_t end_idx,
                  std::size_t anchor_idx) {
  const std::vector<double> arc = cumulative_arc_length(slice(line, begin_idx, end_idx));
  const double anchor_arc = arc[anchor_idx - begin_idx];
  AxisLine axis;
  const Eigen::Vector3d chord = position_of(line[end_idx]) - position_of(line[begin_idx]);
  if (end_idx - begin_idx < 3 || !(arc.back() > 0.0)) {
    axis.point = position_of(line[anchor_idx]);
    axis.direction = chord.norm() > 0.0 ? chord.normalized() : Eigen::Vector3d::UnitZ();
    return axis;
  }
  // Normal equations on s scaled to the window's length, so that the matrix is well conditioned.
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d moments = Eigen::Matrix3d::Zero();  // row j: sum of basis_j · position
  for (std::size_t k = begin_idx; k <= end_idx; ++k) {
    const double u = (arc[k - begin_idx] - anchor_arc) / arc.back();
    const Eigen::Vector3d basis(1.0, u, u * u);
    normal += basis * basis.transpose();
    moments += basis * position_of(line[k]).transpose();
  }
  const Eigen::Matrix3d coefficients = normal.ldlt().solve(moments);
  axis.point = coefficients.row(0).transpose();
  const Eigen::Vector3d tangent = coefficients.row(1).transpose();
  axis.direction = tangent.norm() > 0.0 ? tangent.normalized() : chord.normalized();
  if (axis.direction.dot(chord) < 0.0) axis.direction = -axis.direction;
  return axis;
}

// The point nearest (least squares) to all `axes`, pulled towards `prior` with weight
// `prior_weight` (which keeps the point defined when the axes are near-parallel):
//   minimise sum_i |(I - t_i t_i^T)(x - c_i)|^2 + w |x - prior|^2.
Eigen::Vector3d nearest_to_axes(const std::vector<AxisLine>& axes, const Eigen::Vector3d& prior,
                                double prior_weight) {
  Eigen::Matrix3d a = prior_weight * Eigen::Matrix3d::Identity();
  Eigen::Vector3d b = prior_weight * prior;
  for (const AxisLine& axis : axes) {
    const Eigen::Matrix3d projector =
        Eigen::Matrix3d::Identity() - axis.direction * axis.direction.transpose();
    a += projector;
    b += projector * axis.point;
  }
  return a.ldlt().solve(b);
}

const CenterlinePolyline& points_of(const Network& network, int id) {
  return network.vessels[static_cast<std::size_t>(id)].points;
}

// The centerlines of `parent`'s daughters other than `child`.
std::vector<const CenterlinePolyline*> siblings_of(const Network& network, const Vessel& parent, int child) {
  std::vector<const CenterlinePolyline*> siblings;
  for (int other : parent.children) {
    if (other != child) siblings.push_back(&points_of(network, other));
  }
  return siblings;
}

// A daughter's own axis, from its ostium on (past the shared lumen and the bulb), over
// axis_window_radii of its radius there.
AxisLine daughter_axis(const CenterlinePolyline& points, std::size_t ostium,
                       const JunctionCorrectionOptions& options) {
  const std::vector<double> arc = cumulative_arc_length(points);
  const std::size_t axis_end_idx =
      std::max(std::min(ostium + 1, points.size() - 1),
               index_at_arc(arc, arc[ostium] + options.axis_window_radii * points[ostium].radius));
  const std::size_t axis_begin_idx = std::min(ostium, axis_end_idx - 1);
  return fit_axis(points, axis_begin_idx, axis_end_idx, axis_begin_idx);
}

// The parent's own axis, over a stretch of axis_window_radii ending one radius before the raw
// junction. Within a radius of the junction the parent's inscribed spheres reach into the
// daughters' openings, and the centerline there is the bulb's medial line, not the trunk's axis: it
// bends towards the daughter it leads to. A tangent tilted by that bend would move the junction
// along the parent, where it sets the lengths of the parent and of every daughter.
AxisLine parent_axis(const CenterlinePolyline& points, const std::vector<double>& arc,
                     const JunctionCorrectionOptions& options) {
  constexpr double kParentAxisGapRadii = 1.0;
  const double radius = points.back().radius;
  const std::size_t last_idx = points.size() - 1;
  const std::size_t axis_end_idx =
      std::max<std::size_t>(1, index_at_arc(arc, arc.back() - kParentAxisGapRadii * radius));
  const std::size_t axis_begin_idx =
      std::min(axis_end_idx - 1,
               index_at_arc(arc, arc.back() - (kParentAxisGapRadii + options.axis_window_radii) * radius));
  return fit_axis(points, axis_begin_idx, std::min(axis_end_idx, last_idx), std::min(axis_end_idx, last_idx));
}

// Each daughter's ostium (an index into its points) and own axis, in the order of parent.children.
struct Daughters {
  std::vector<std::size_t> ostia;
  std::vector<AxisLine> axes;
  Eigen::Vector3d ostia_centre = Eigen::Vector3d::Zero();
};

Daughters daughters_at(const Network& network, const Vessel& parent,
                       const JunctionCorrectionOptions& options) {
  Daughters daughters;
  for (int child : parent.children) {
    const CenterlinePolyline& points = points_of(network, child);
    require(points.size() >= 2,
            "junction correction needs the centerline points of vessel " + std::to_string(child));
    const std::size_t ostium = ostium_idx(points, siblings_of(network, parent, child),
                                          options.sphere_fraction, options.max_daughter_fraction);
    daughters.ostia.push_back(ostium);
    daughters.ostia_centre += position_of(points[ostium]);
    daughters.axes.push_back(daughter_axis(points, ostium, options));
  }
  daughters.ostia_centre /= static_cast<double>(parent.children.size());
  return daughters;
}

// The branch point: where the parent's and the daughters' axes meet (`axes`: the daughters', then
// the parent's). The prior weight is small against the axes' (each contributes sin^2 of its angle to
// the others, about 0.1-1 at the branching angles of real trees): it decides only along directions
// the axes leave undetermined, the axis of a narrow fork of near-parallel vessels (under about 6
// degrees apart), where the ostia's centre is the best guess. It must be small because that centre
// lies about a daughter radius downstream of the branch point: a weight w against axes of total
// weight A pulls the junction w/A of the way there.
Eigen::Vector3d branch_point(const Network& network, const Vessel& parent, const Daughters& daughters,
                             const std::vector<AxisLine>& axes) {
  constexpr double kPriorWeight = 0.01;
  Eigen::Vector3d junction = nearest_to_axes(axes, daughters.ostia_centre, kPriorWeight);
  // The branch point lies upstream of every ostium, on its daughter's axis; when the axes say
  // otherwise (a daughter bending sharply past its ostium) the ostia's centre is kept.
  for (std::size_t c = 0; c < parent.children.size(); ++c) {
    const CenterlinePolyline& points = points_of(network, parent.children[c]);
    if ((position_of(points[daughters.ostia[c]]) - junction).dot(axes[c].direction) < 0.0)
      junction = daughters.ostia_centre;
  }
  return junction;
}

// The lumen up to the branch point is the parent's: it keeps its own radius to there. Where the
// centerlines ran together past the branch point the parent is cut back to it (never by more than
// max_daughter_fraction of its length, so that it cannot vanish).
void end_parent_at(Vessel& parent, const Eigen::Vector3d& junction, const std::vector<double>& parent_arc,
                   const AxisLine& axis, const JunctionCorrectionOptions& options) {
  const double min_parent_arc = (1.0 - options.max_daughter_fraction) * parent_arc.back();
  while (parent.points.size() > 2 && parent_arc[parent.points.size() - 2] >= min_parent_arc &&
         (position_of(parent.points.back()) - junction).dot(axis.direction) > 0.0) {
    parent.points.pop_back();
  }
  parent.points.push_back(make_point(junction, parent.points.back().radius));
  parent.length = centerline_length(parent.points);
}

// The daughter from the junction on, continuing at its ostium: the shared lumen is the parent's.
void start_daughter_at(Vessel& child, const Eigen::Vector3d& junction, std::size_t ostium) {
  CenterlinePolyline recut{make_point(junction, child.points[ostium].radius)};
  recut.insert(recut.end(), child.points.begin() + static_cast<std::ptrdiff_t>(ostium), child.points.end());
  child.points = std::move(recut);
  child.length = centerline_length(child.points);
}

// Corrects the junction at the end of `parent` (two or more children).
JunctionShift correct_junction(Network& network, Vessel& parent, const JunctionCorrectionOptions& options) {
  require(parent.points.size() >= 2,
          "junction correction needs the centerline points of vessel " + std::to_string(parent.id));
  const Daughters daughters = daughters_at(network, parent, options);
  const std::vector<double> parent_arc = cumulative_arc_length(parent.points);
  const AxisLine trunk_axis = parent_axis(parent.points, parent_arc, options);
  std::vector<AxisLine> axes = daughters.axes;
  axes.push_back(trunk_axis);
  const Eigen::Vector3d junction = branch_point(network, parent, daughters, axes);

  JunctionShift shift;
  shift.parent_id = parent.id;
  shift.raw_position = parent.points.back().position;
  shift.corrected_position = {junction.x(), junction.y(), junction.z()};
  shift.shift = (junction - position_of(parent.points.back())).norm();

  end_parent_at(parent, junction, parent_arc, trunk_axis, options);
  for (std::size_t c = 0; c < parent.children.size(); ++c) {
    start_daughter_at(network.vessels[static_cast<std::size_t>(parent.children[c])], junction,
                      daughters.ostia[c]);
  }
  return shift;
}

}  // namespace

void JunctionCorrectionOptions::check() const {
  require_option(sphere_fraction > 0.0, "ostium_sphere_fraction", "must be positive");
  require_option(max_daughter_fraction >= 0.0 && max_daughter_fraction < 1.0, "ostium_max_daughter_fraction",
                 "must be in [0, 1)");
  require_option(axis_window_radii > 0.0, "junction_axis_radii", "must be positive");
  require_option(min_separation_radii >= 0.0, "junction_min_separation_radii", "must be zero or positive");
  require_option(max_daughters == 0 || max_daughters >= 2, "junction_max_daughters",
                 "must be 0 (no limit) or at least 2");
}

std::vector<JunctionShift> correct_junctions(Network& network, const JunctionCorrectionOptions& options) {
  options.check();
  std::vector<JunctionShift> shifts;
  std::deque<int> queue{0};
  while (!queue.empty()) {
    Vessel& parent = network.vessels[static_cast<std::size_t>(queue.front())];
    queue.pop_front();
    for (int child : parent.children) queue.push_back(child);
    if (parent.children.size() >= 2) shifts.push_back(correct_junction(network, parent, options));
  }
  return shifts;
}

namespace {

// A vessel between two junctions, which runs, once corrected, from its parent's junction to its own.
struct CloseJunctions {
  int id = 0;
  double separation = 0.0;  // between the two corrected junctions
  double radius = 0.0;
};

// The vessels of the corrected network whose junctions lie too close to be two, the closest first.
std::vector<CloseJunctions> close_junctions(const Network& corrected,
                                            const JunctionCorrectionOptions& options) {
  std::vector<CloseJunctions> candidates;
  for (const Vessel& v : corrected.vessels) {
    if (!v.parent || v.children.size() < 2 || v.points.size() < 2) continue;
    // Merged, the parent's junction would have its other daughters and all of v's.
    const std::size_t merged_daughters =
        corrected.vessels[static_cast<std::size_t>(*v.parent)].children.size() - 1 + v.children.size();
    if (options.max_daughters > 0 && merged_daughters > static_cast<std::size_t>(options.max_daughters))
      continue;
    const double radius = 0.5 * (v.radius_in + v.radius_out);
    const double separation = (position_of(v.points.back()) - position_of(v.points.front())).norm();
    if (separation < options.min_separation_radii * radius) candidates.push_back({v.id, separation, radius});
  }
  std::sort(candidates.begin(), candidates.end(), [](const CloseJunctions& a, const CloseJunctions& b) {
    return a.separation / a.radius < b.separation / b.radius;
  });
  return candidates;
}

std::string merge_report(const Vessel& traced, const Vessel& corrected, const CloseJunctions& c,
                         const JunctionCorrectionOptions& options, const char* unit) {
  const auto& a = corrected.points.front().position;
  const auto& b = corrected.points.back().position;
  std::ostringstream text;
  text.precision(4);
  text << "close junctions merged: the corrected junctions at (" << a[0] << ", " << a[1] << ", " << a[2]
       << ") and (" << b[0] << ", " << b[1] << ", " << b[2] << ") are " << c.separation << " " << unit
       << " apart, closer than " << options.min_separation_radii << " radii of the vessel between them ("
       << options.min_separation_radii * c.radius << " " << unit
       << "); the vessel between them is removed and its " << traced.children.size()
       << " daughters leave the first junction (one junction of higher order)";
  return text.str();
}

}  // namespace

CorrectedJunctions correct_and_merge_junctions(Network& network, const JunctionCorrectionOptions& options) {
  options.check();
  CorrectedJunctions result;
  const char* unit = length_unit_name(network.length_unit);
  while (true) {
    Network corrected = network;
    std::vector<JunctionShift> shifts = correct_junctions(corrected, options);
    const std::vector<CloseJunctions> candidates = close_junctions(corrected, options);
    if (candidates.empty()) {
      network = std::move(corrected);
      result.shifts = std::move(shifts);
      return result;
    }
    // The closest first; a vessel next to one already folded, or a sibling of one (whose junction
    // has grown, so that the daughter limit would be judged on stale counts), waits for the next
    // round, in which its junctions are corrected again with the merged junction's daughters.
    std::set<int> folded;
    std::set<int> grown;  // the parents of folded vessels
    for (const CloseJunctions& c : candidates) {
      const Vessel& v = network.vessels[static_cast<std::size_t>(c.id)];
      const bool next_to_folded = folded.count(*v.parent) != 0 || grown.count(*v.parent) != 0 ||
                                  std::any_of(v.children.begin(), v.children.end(),
                                              [&](int child) { return folded.count(child) != 0; });
      if (next_to_folded) continue;
      folded.insert(c.id);
      grown.insert(*v.parent);
      result.merges.push_back(
          merge_report(v, corrected.vessels[static_cast<std::size_t>(c.id)], c, options, unit));
    }
    network = renumber_breadth_first(with_vessels_collapsed(network, folded), "");
  }
}

}  // namespace hepaflow
