#include "graph/junction_correction.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <deque>
#include <set>
#include <sstream>

#include "graph/polyline.h"
#include "graph/tree_edit.h"
#include "pipeline/error.h"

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

}  // namespace

void JunctionCorrectionOptions::check() const {
  require(sphere_fraction > 0.0, "ostium_sphere_fraction must be positive");
  require(max_daughter_fraction >= 0.0 && max_daughter_fraction < 1.0,
          "ostium_max_daughter_fraction must be in [0, 1)");
  require(axis_window_radii > 0.0, "junction_axis_radii must be positive");
  require(min_separation_radii >= 0.0, "junction_min_separation_radii must be zero or positive");
}

std::vector<JunctionShift> correct_junctions(Network& network, const JunctionCorrectionOptions& options) {
  options.check();
  std::vector<JunctionShift> shifts;
  std::deque<int> queue{0};
  while (!queue.empty()) {
    Vessel& parent = network.vessels[static_cast<std::size_t>(queue.front())];
    queue.pop_front();
    for (int child : parent.children) queue.push_back(child);
    if (parent.children.size() < 2) continue;
    require(parent.points.size() >= 2,
            "junction correction needs the centerline points of vessel " + std::to_string(parent.id));
    std::vector<std::size_t> ostia;
    std::vector<AxisLine> axes;
    Eigen::Vector3d ostia_centre = Eigen::Vector3d::Zero();
    for (int child : parent.children) {
      std::vector<const CenterlinePolyline*> siblings;
      for (int other : parent.children) {
        if (other != child) siblings.push_back(&network.vessels[static_cast<std::size_t>(other)].points);
      }
      const CenterlinePolyline& points = network.vessels[static_cast<std::size_t>(child)].points;
      require(points.size() >= 2,
              "junction correction needs the centerline points of vessel " + std::to_string(child));
      const std::size_t ostium =
          ostium_idx(points, siblings, options.sphere_fraction, options.max_daughter_fraction);
      ostia.push_back(ostium);
      ostia_centre += position_of(points[ostium]);
      // The daughter's own axis, from its ostium on (past the shared lumen and the bulb).
      const std::vector<double> arc = cumulative_arc_length(points);
      const std::size_t axis_end_idx =
          std::max(std::min(ostium + 1, points.size() - 1),
                   index_at_arc(arc, arc[ostium] + options.axis_window_radii * points[ostium].radius));
      const std::size_t axis_begin_idx = std::min(ostium, axis_end_idx - 1);
      axes.push_back(fit_axis(points, axis_begin_idx, axis_end_idx, axis_begin_idx));
    }
    ostia_centre /= static_cast<double>(parent.children.size());
    // The parent's own axis, over a stretch of axis_window_radii ending one radius before the raw
    // junction. Within a radius of the junction the parent's inscribed spheres reach into the
    // daughters' openings, and the centerline there is the bulb's medial line, not the trunk's axis:
    // it bends towards the daughter it leads to (the raw junction is where the lines were last within
    // divergence_fraction of a radius, on Voronoi centerlines 0.5 +- 0.4 daughter radii before the
    // branch point). A tangent tilted by that bend moves the junction along the parent, where it
    // sets the lengths: ending the window half a radius before the raw junction left the corrected
    // junctions of tests/graph/test_graph_pipeline_phantom.cpp up to 0.95 daughter radii from the
    // branch points (mean 0.18), one radius before up to 0.72 (0.65, mean 0.17, with the prior
    // weight below); on the truth's own points, which have no bulb, it changes nothing that matters
    // (test_graph_phantom.cpp: 0.31 daughter radii at worst either way).
    constexpr double kParentAxisGapRadii = 1.0;
    const std::vector<double> parent_arc = cumulative_arc_length(parent.points);
    const double parent_radius = parent.points.back().radius;
    const std::size_t parent_last_idx = parent.points.size() - 1;
    const std::size_t parent_axis_end_idx = std::max<std::size_t>(
        1, index_at_arc(parent_arc, parent_arc.back() - kParentAxisGapRadii * parent_radius));
    const std::size_t parent_axis_begin_idx = std::min(
        parent_axis_end_idx - 1,
        index_at_arc(parent_arc,
                     parent_arc.back() - (kParentAxisGapRadii + options.axis_window_radii) * parent_radius));
    const AxisLine parent_axis =
        fit_axis(parent.points, parent_axis_begin_idx, std::min(parent_axis_end_idx, parent_last_idx),
                 std::min(parent_axis_end_idx, parent_last_idx));
    axes.push_back(parent_axis);

    // The branch point: where the parent's and the daughters' axes meet. The prior weight is small
    // against the axes' (each contributes sin^2 of its angle to the others, ~0.1-1 at the branching
    // angles of real trees): it decides only along directions the axes leave undetermined, the
    // axis of a narrow fork of near-parallel vessels (under ~6 degrees apart), where the ostia's
    // centre is the best guess. It must be small because that centre lies about a daughter radius
    // downstream of the branch point: a weight w against axes of total weight A pulls the junction
    // w/A of the way there. At 0.05 the corrected junctions lay on average 0.09 daughter radii
    // downstream of the branch points on the phantom's Voronoi centerlines, and at 0.01 their mean
    // distance from the branch points on the truth's own points falls from 0.09 to 0.05 radii
    // (worst 0.31 to 0.24).
    constexpr double kPriorWeight = 0.01;
    Eigen::Vector3d junction = nearest_to_axes(axes, ostia_centre, kPriorWeight);
    // The branch point lies upstream of every ostium, on its daughter's axis; when the axes say
    // otherwise (a daughter bending sharply past its ostium) the ostia's centre is kept.
    for (std::size_t c = 0; c < parent.children.size(); ++c) {
      const CenterlinePolyline& points = network.vessels[static_cast<std::size_t>(parent.children[c])].points;
      if ((position_of(points[ostia[c]]) - junction).dot(axes[c].direction) < 0.0) junction = ostia_centre;
    }

    JunctionShift shift;
    shift.parent_id = parent.id;
    shift.raw_position = parent.points.back().position;
    shift.corrected_position = {junction.x(), junction.y(), junction.z()};
    shift.shift = (junction - position_of(parent.points.back())).norm();
    shifts.push_back(shift);

    // The lumen up to the branch point is the parent's: it keeps its own radius to there. Where the
    // centerlines ran together past the branch point the parent is cut back to it (never by more than
    // max_daughter_fraction of its length, so that it cannot vanish).
    const double min_parent_arc = (1.0 - options.max_daughter_fraction) * parent_arc.back();
    while (parent.points.size() > 2 && parent_arc[parent.points.size() - 2] >= min_parent_arc &&
           (position_of(parent.points.back()) - junction).dot(parent_axis.direction) > 0.0) {
      parent.points.pop_back();
    }
    parent.points.push_back(make_point(junction, parent.points.back().radius));
    parent.length = centerline_length(parent.points);
    for (std::size_t c = 0; c < parent.children.size(); ++c) {
      Vessel& child = network.vessels[static_cast<std::size_t>(parent.children[c])];
      CenterlinePolyline recut{make_point(junction, child.points[ostia[c]].radius)};
      recut.insert(recut.end(), child.points.begin() + static_cast<std::ptrdiff_t>(ostia[c]),
                   child.points.end());
      child.points = std::move(recut);
      child.length = centerline_length(child.points);
    }
  }
  return shifts;
}

CorrectedJunctions correct_and_merge_junctions(Network& network, const JunctionCorrectionOptions& options) {
  options.check();
  CorrectedJunctions result;
  const char* unit = length_unit_name(network.length_unit);
  while (true) {
    Network corrected = network;
    std::vector<JunctionShift> shifts = correct_junctions(corrected, options);
    // A vessel between two junctions runs, once corrected, from its parent's junction to its own.
    struct Candidate {
      int id = 0;
      double separation = 0.0;  // between the two corrected junctions
      double radius = 0.0;
    };
    std::vector<Candidate> candidates;
    for (const Vessel& v : corrected.vessels) {
      if (!v.parent || v.children.size() < 2 || v.points.size() < 2) continue;
      const double radius = 0.5 * (v.radius_in + v.radius_out);
      const double separation = (position_of(v.points.back()) - position_of(v.points.front())).norm();
      if (separation < options.min_separation_radii * radius)
        candidates.push_back({v.id, separation, radius});
    }
    if (candidates.empty()) {
      network = std::move(corrected);
      result.shifts = std::move(shifts);
      return result;
    }
    // The closest first; a vessel next to one already folded waits for the next round, in which its
    // junctions are corrected again with the merged junction's daughters.
    std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
      return a.separation / a.radius < b.separation / b.radius;
    });
    std::set<int> folded;
    for (const Candidate& c : candidates) {
      const Vessel& v = network.vessels[static_cast<std::size_t>(c.id)];
      const bool next_to_folded =
          folded.count(*v.parent) != 0 || std::any_of(v.children.begin(), v.children.end(),
                                                      [&](int child) { return folded.count(child) != 0; });
      if (next_to_folded) continue;
      folded.insert(c.id);
      const auto& a = corrected.vessels[static_cast<std::size_t>(c.id)].points.front().position;
      const auto& b = corrected.vessels[static_cast<std::size_t>(c.id)].points.back().position;
      std::ostringstream text;
      text.precision(4);
      text << "close junctions merged: the corrected junctions at (" << a[0] << ", " << a[1] << ", " << a[2]
           << ") and (" << b[0] << ", " << b[1] << ", " << b[2] << ") are " << c.separation << " " << unit
           << " apart, closer than " << options.min_separation_radii << " radii of the vessel between them ("
           << options.min_separation_radii * c.radius << " " << unit
           << "); the vessel between them is removed and its " << v.children.size()
           << " daughters leave the first junction (one junction of higher order)";
      result.merges.push_back(text.str());
    }
    network = renumber_breadth_first(with_vessels_collapsed(network, folded), "");
  }
}

}  // namespace hepaflow
