#include "graph/tree_edit.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "graph/polyline.h"

namespace hepaflow {
namespace {

int depth_of(const Network& network, int id) {
  int depth = 0;
  for (auto parent = network.vessels[static_cast<std::size_t>(id)].parent; parent;
       parent = network.vessels[static_cast<std::size_t>(*parent)].parent) {
    ++depth;
  }
  return depth;
}

}  // namespace

Network without_vessels(const Network& network, const std::set<int>& removed) {
  std::map<int, int> new_id_of;
  for (const Vessel& v : network.vessels) {
    if (removed.count(v.id) == 0) new_id_of.emplace(v.id, static_cast<int>(new_id_of.size()));
  }
  Network kept = network;
  kept.vessels.clear();
  for (const Vessel& v : network.vessels) {
    if (removed.count(v.id) != 0) continue;
    Vessel copy = v;
    copy.id = new_id_of.at(v.id);
    if (copy.parent) copy.parent = new_id_of.at(*copy.parent);
    copy.children.clear();
    for (int child : v.children) {
      if (removed.count(child) == 0) copy.children.push_back(new_id_of.at(child));
    }
    kept.vessels.push_back(std::move(copy));
  }
  return kept;
}

std::vector<int> merge_series_vessels(Network& network) {
  std::set<int> absorbed_into;
  while (true) {
    int parent_id = -1;
    for (const Vessel& v : network.vessels) {
      if (v.children.size() == 1) {
        parent_id = v.id;
        break;
      }
    }
    if (parent_id < 0) break;
    Vessel& parent = network.vessels[static_cast<std::size_t>(parent_id)];
    const int child_id = parent.children.front();
    const Vessel child = network.vessels[static_cast<std::size_t>(child_id)];
    std::size_t first = 0;
    if (!parent.points.empty() && !child.points.empty() &&
        (position_of(parent.points.back()) - position_of(child.points.front())).norm() <= 1e-12) {
      first = 1;
    }
    parent.points.insert(parent.points.end(), child.points.begin() + static_cast<std::ptrdiff_t>(first),
                         child.points.end());
    parent.children = child.children;
    for (int grandchild : child.children) {
      network.vessels[static_cast<std::size_t>(grandchild)].parent = parent_id;
    }
    network.vessels[static_cast<std::size_t>(child_id)].children.clear();
    network = without_vessels(network, {child_id});
    // Ids above the removed one moved down by one; so did the ids recorded so far.
    std::set<int> renumbered;
    for (int id : absorbed_into) renumbered.insert(id > child_id ? id - 1 : id);
    renumbered.insert(parent_id > child_id ? parent_id - 1 : parent_id);
    absorbed_into = std::move(renumbered);
  }
  return {absorbed_into.begin(), absorbed_into.end()};
}

Network with_vessels_collapsed(const Network& network, const std::set<int>& collapsed) {
  Network folded = network;
  // Deepest first: folding a vessel moves its daughters to its parent, which may be folded next.
  std::vector<int> order(collapsed.begin(), collapsed.end());
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return depth_of(network, a) > depth_of(network, b); });
  for (int id : order) {
    Vessel& vessel = folded.vessels[static_cast<std::size_t>(id)];
    const int parent_id = vessel.parent.value();
    for (int child_id : vessel.children) {
      Vessel& child = folded.vessels[static_cast<std::size_t>(child_id)];
      CenterlinePolyline points = vessel.points;
      const bool shared_point =
          !points.empty() && !child.points.empty() &&
          (position_of(points.back()) - position_of(child.points.front())).norm() <= 1e-12;
      points.insert(points.end(), child.points.begin() + (shared_point ? 1 : 0), child.points.end());
      child.points = std::move(points);
      child.parent = parent_id;
    }
    std::vector<int>& siblings = folded.vessels[static_cast<std::size_t>(parent_id)].children;
    const auto at = std::find(siblings.begin(), siblings.end(), id);
    const std::vector<int> daughters = vessel.children;
    siblings.insert(siblings.erase(at), daughters.begin(), daughters.end());
    vessel.children.clear();
  }
  return without_vessels(folded, collapsed);
}

void set_raw_dimensions(Vessel& vessel) {
  vessel.length = centerline_length(vessel.points);
  double sum = 0.0;
  double sum_squares = 0.0;
  for (const CenterlinePoint& p : vessel.points) {
    sum += p.radius;
    sum_squares += p.radius * p.radius;
  }
  const double n = static_cast<double>(vessel.points.size());
  const double mean = n > 0 ? sum / n : 0.0;
  vessel.radius_in = vessel.radius_out = mean;
  vessel.radius_sd = n > 1 ? std::sqrt(std::max(0.0, (sum_squares - n * mean * mean) / (n - 1))) : 0.0;
}

}  // namespace hepaflow
