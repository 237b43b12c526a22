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

// The inscribed spheres of every vessel's points in a k-d tree whose nodes know the box of their
// spheres' centres and their largest radius, so that the distance from a point to the union of the
// spheres of the vessels still in place visits the nodes nearby only. A box per vessel does not
// prune where many vessels meet (every daughter's box holds the junction): the exit test then
// compared every point with every other vessel's points, quadratic in the number of vessels.
class SphereTree {
 public:
  explicit SphereTree(const Network& network) {
    for (const Vessel& v : network.vessels) {
      for (const CenterlinePoint& point : v.points) spheres_.push_back({point.position, point.radius, v.id});
    }
    if (!spheres_.empty()) build(0, spheres_.size());
  }

  // min over the spheres of the vessels other than `self` and not in `gone` of |x − c| − r, exact;
  // infinite when there is none.
  double signed_distance(const std::array<double, 3>& x, int self, const std::set<int>& gone) const {
    double best = std::numeric_limits<double>::infinity();
    if (!nodes_.empty()) search(0, x, self, gone, best);
    return best;
  }

 private:
  struct Sphere {
    std::array<double, 3> centre;
    double radius;
    int vessel_id;
  };
  struct Node {
    std::array<double, 3> lo, hi;  // box of the centres
    double max_radius = 0.0;
    std::size_t begin = 0, end = 0;  // its spheres in spheres_
    int low_child = -1, high_child = -1;
  };
  static constexpr std::size_t kLeafSize = 8;

  int build(std::size_t begin, std::size_t end) {
    Node node;
    node.begin = begin;
    node.end = end;
    node.lo.fill(std::numeric_limits<double>::infinity());
    node.hi.fill(-std::numeric_limits<double>::infinity());
    for (std::size_t i = begin; i < end; ++i) {
      for (int a = 0; a < 3; ++a) {
        node.lo[a] = std::min(node.lo[a], spheres_[i].centre[a]);
        node.hi[a] = std::max(node.hi[a], spheres_[i].centre[a]);
      }
      node.max_radius = std::max(node.max_radius, spheres_[i].radius);
    }
    const int idx = static_cast<int>(nodes_.size());
    nodes_.push_back(node);
    if (end - begin <= kLeafSize) return idx;
    int axis = 0;
    for (int a = 1; a < 3; ++a) {
      if (node.hi[a] - node.lo[a] > node.hi[axis] - node.lo[axis]) axis = a;
    }
    const std::size_t middle = begin + (end - begin) / 2;
    std::nth_element(spheres_.begin() + static_cast<std::ptrdiff_t>(begin),
                     spheres_.begin() + static_cast<std::ptrdiff_t>(middle),
                     spheres_.begin() + static_cast<std::ptrdiff_t>(end),
                     [axis](const Sphere& a, const Sphere& b) { return a.centre[axis] < b.centre[axis]; });
    const int low = build(begin, middle);
    const int high = build(middle, end);
    nodes_[static_cast<std::size_t>(idx)].low_child = low;
    nodes_[static_cast<std::size_t>(idx)].high_child = high;
    return idx;
  }

  // No sphere of the node comes closer to `x` than this (minus: `x` may be inside one).
  double lower_bound(const Node& node, const std::array<double, 3>& x) const {
    double squared = 0.0;
    for (int a = 0; a < 3; ++a) {
      const double outside = std::max({node.lo[a] - x[a], 0.0, x[a] - node.hi[a]});
      squared += outside * outside;
    }
    return std::sqrt(squared) - node.max_radius;
  }

  void search(int node_idx, const std::array<double, 3>& x, int self, const std::set<int>& gone,
              double& best) const {
    const Node& node = nodes_[static_cast<std::size_t>(node_idx)];
    if (lower_bound(node, x) >= best) return;
    if (node.low_child < 0) {
      for (std::size_t i = node.begin; i < node.end; ++i) {
        const Sphere& s = spheres_[i];
        if (s.vessel_id == self || gone.contains(s.vessel_id)) continue;
        const double d = std::hypot(x[0] - s.centre[0], x[1] - s.centre[1], x[2] - s.centre[2]);
        best = std::min(best, d - s.radius);
      }
      return;
    }
    int first = node.low_child, second = node.high_child;
    if (lower_bound(nodes_[static_cast<std::size_t>(second)], x) <
        lower_bound(nodes_[static_cast<std::size_t>(first)], x)) {
      std::swap(first, second);
    }
    search(first, x, self, gone, best);
    search(second, x, self, gone, best);
  }

  std::vector<Sphere> spheres_;
  std::vector<Node> nodes_;  // nodes_[0] the root
};

// How far the centerline of `v` gets outside the lumen of every vessel not in `gone`, in local radii:
// the largest, over v's points q, of the signed distance of q to the union of the others' inscribed
// spheres (min over those spheres of |q − c| − r, exact where q is outside the union) divided by
// q's own radius, at least −1. Negative when the whole centerline runs inside the others' lumen;
// infinite when no other vessel is left.
double exit_radii(const Vessel& v, const SphereTree& spheres, const std::set<int>& gone) {
  double exit = -1.0;
  for (const CenterlinePoint& q : v.points) {
    const double to_others = spheres.signed_distance(q.position, v.id, gone);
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
  const SphereTree spheres(network);
  std::vector<std::pair<double, int>> order;
  for (const Vessel& v : network.vessels) {
    if (!v.parent || !v.is_terminal() || spurious.contains(v.id) || v.points.empty()) continue;
    order.emplace_back(exit_radii(v, spheres, spurious), v.id);
  }
  std::sort(order.begin(), order.end());
  const char* unit = length_unit_name(network.length_unit);
  for (const auto& [first_exit, id] : order) {
    if (first_exit >= options.min_exit_radii) break;  // removals only move the others farther out
    const Vessel& v = network.vessels[static_cast<std::size_t>(id)];
    const double exit = exit_radii(v, spheres, spurious);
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
