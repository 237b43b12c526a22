#include "graph/cleaning.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>
#include <vector>

#include "graph/tree_edit.h"
#include "pipeline/error.h"
#include "pipeline/options.h"

namespace hepaflow {

namespace {

double mean_radius(const Vessel& v) { return 0.5 * (v.radius_in + v.radius_out); }

// A vessel's points' bounding box and largest sphere: a lower bound of the distance from a point to
// the vessel's lumen, so that the exit test visits only the vessels nearby.
struct LumenBox {
  std::array<double, 3> lo{}, hi{};
  double max_radius = 0.0;

  explicit LumenBox(const Vessel& v) {
    lo.fill(std::numeric_limits<double>::infinity());
    hi.fill(-std::numeric_limits<double>::infinity());
    for (const CenterlinePoint& point : v.points) {
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], point.position[a]);
        hi[a] = std::max(hi[a], point.position[a]);
      }
      max_radius = std::max(max_radius, point.radius);
    }
  }
  // No sphere of the vessel comes closer to `x` than this (minus: `x` may be inside one).
  double lower_bound(const std::array<double, 3>& x) const {
    double squared = 0.0;
    for (int a = 0; a < 3; ++a) {
      const double outside = std::max({lo[a] - x[a], 0.0, x[a] - hi[a]});
      squared += outside * outside;
    }
    return std::sqrt(squared) - max_radius;
  }
};

// How far the centerline of `v` gets outside the lumen of every vessel not in `gone`, in local radii:
// the largest, over v's points q, of the signed distance of q to the union of the others' inscribed
// spheres (min over those spheres of |q − c| − r, exact where q is outside the union) divided by
// q's own radius, at least −1. Negative when the whole centerline runs inside the others' lumen;
// infinite when no other vessel is left.
double exit_radii(const Network& network, const Vessel& v, const std::vector<LumenBox>& boxes,
                  const std::set<int>& gone) {
  double exit = -1.0;
  for (const CenterlinePoint& q : v.points) {
    double to_others = std::numeric_limits<double>::infinity();
    for (const Vessel& other : network.vessels) {
      if (other.id == v.id || gone.contains(other.id)) continue;
      if (boxes[static_cast<std::size_t>(other.id)].lower_bound(q.position) >= to_others) continue;
      for (const CenterlinePoint& s : other.points) {
        const double d = std::hypot(q.position[0] - s.position[0], q.position[1] - s.position[1],
                                    q.position[2] - s.position[2]);
        to_others = std::min(to_others, d - s.radius);
      }
    }
    if (q.radius > 0.0) exit = std::max(exit, to_others / q.radius);
  }
  return exit;
}

std::string position_text(const Vessel& v) {
  if (v.points.empty()) return "";
  std::ostringstream text;
  text.precision(4);
  const auto& p = v.points.front().position;
  text << " at (" << p[0] << ", " << p[1] << ", " << p[2] << ")";
  return text.str();
}

// The terminals without a lumen of their own (CleaningOptions::min_exit_radii), added to `spurious`,
// which holds those already found. The one that gets least far out is judged first and each is judged
// without those removed before it: of a ribbon's parallel traces, inside each other's lumen, one stays.
void add_terminals_without_own_lumen(const Network& network, const CleaningOptions& options,
                                     std::set<int>& spurious, std::vector<std::string>& removals) {
  if (options.min_exit_radii <= -1.0) return;
  std::vector<LumenBox> boxes;
  boxes.reserve(network.vessels.size());
  for (const Vessel& v : network.vessels) boxes.emplace_back(v);
  std::vector<std::pair<double, int>> order;
  for (const Vessel& v : network.vessels) {
    if (!v.parent || !v.is_terminal() || spurious.contains(v.id) || v.points.empty()) continue;
    order.emplace_back(exit_radii(network, v, boxes, spurious), v.id);
  }
  std::sort(order.begin(), order.end());
  const char* unit = length_unit_name(network.length_unit);
  for (const auto& [first_exit, id] : order) {
    if (first_exit >= options.min_exit_radii) break;  // removals only move the others farther out
    const Vessel& v = network.vessels[static_cast<std::size_t>(id)];
    const double exit = exit_radii(network, v, boxes, spurious);
    if (!(exit < options.min_exit_radii)) continue;
    spurious.insert(id);
    std::ostringstream text;
    text.precision(3);
    text << "spurious branch removed: terminal vessel of length " << v.length << " " << unit
         << position_text(v) << " has no lumen of its own: its centerline ";
    if (exit < 0.0) {
      text << "runs inside the other vessels' lumen";
    } else {
      text << "gets only " << exit << " of its radii outside the other vessels' lumen";
    }
    text << " (min_exit_radii " << options.min_exit_radii << ")";
    removals.push_back(text.str());
  }
}

}  // namespace

void CleaningOptions::check() const {
  require_option(min_terminal_length_radii >= 0.0, "min_terminal_length_radii", "must be zero or positive");
  require_option(std::isfinite(min_exit_radii) && min_exit_radii >= -1.0, "min_exit_radii",
                 "must be a number of at least -1 (-1 keeps all)");
}

std::vector<std::string> clean_network(Network& network, const CleaningOptions& options,
                                       const ChangepointOptions& radius_options) {
  options.check();
  std::vector<std::string> removals;
  const char* unit = length_unit_name(network.length_unit);
  while (true) {
    std::set<int> spurious;
    for (const Vessel& v : network.vessels) {
      if (!v.parent || !v.is_terminal()) continue;
      const Vessel& parent = network.vessels[static_cast<std::size_t>(*v.parent)];
      const double parent_radius = mean_radius(parent);
      const double threshold = options.min_terminal_length_radii * parent_radius;
      // The lumen a terminal shows reaches its last inscribed sphere's radius past its last point.
      const double end_radius = v.points.empty() ? 0.0 : v.points.back().radius;
      const double reach = v.length + end_radius;
      if (!(reach < threshold)) continue;
      spurious.insert(v.id);
      std::ostringstream text;
      text.precision(4);
      text << "spurious branch removed: terminal vessel of length " << v.length << " " << unit
           << " (reaching " << reach << " " << unit << " with its end sphere)";
      if (!v.points.empty()) {
        const auto& p = v.points.front().position;
        text << " at (" << p[0] << ", " << p[1] << ", " << p[2] << ")";
      }
      text << " is shorter than " << options.min_terminal_length_radii << " parent radii (" << threshold
           << " " << unit << ")";
      removals.push_back(text.str());
    }
    add_terminals_without_own_lumen(network, options, spurious, removals);
    if (spurious.empty()) break;
    network = without_vessels(network, spurious);
    // A parent left with one daughter was cut at a junction placed with the removed branch: drop the
    // corrected junction point both share, so the merged vessel runs straight from where the lines
    // diverged to where the remaining daughter left the lumen, with no detour towards the stub.
    for (Vessel& parent : network.vessels) {
      if (parent.children.size() != 1) continue;
      Vessel& child = network.vessels[static_cast<std::size_t>(parent.children.front())];
      if (parent.points.size() > 2 && child.points.size() > 2 &&
          parent.points.back().position == child.points.front().position) {
        parent.points.pop_back();
        child.points.erase(child.points.begin());
      }
    }
    for (int id : merge_series_vessels(network)) {
      measure_vessel(network.vessels[static_cast<std::size_t>(id)], radius_options);
    }
  }
  network = renumber_breadth_first(network, "");
  return removals;
}

}  // namespace hepaflow
