#include "centerlines/trunk.h"

#include <algorithm>

#include "centerlines/geometry.h"

namespace hepaflow {
namespace {

// The prefix tree of the paths: one node per path vertex, shared while paths share their prefix.
struct PathTrie {
  struct Node {
    int vertex = -1;
    std::vector<int> children;
  };
  std::vector<Node> nodes;                   // node 0 is the common source
  std::vector<std::vector<int>> path_nodes;  // per path, its nodes from the source

  explicit PathTrie(const std::vector<std::vector<int>>& paths) {
    nodes.push_back({paths.empty() || paths.front().empty() ? -1 : paths.front().front(), {}});
    for (const std::vector<int>& path : paths) {
      std::vector<int>& sequence = path_nodes.emplace_back();
      if (path.empty()) continue;
      int at = 0;
      sequence.push_back(at);
      for (std::size_t i = 1; i < path.size(); ++i) {
        at = child_with_vertex(at, path[i]);
        sequence.push_back(at);
      }
    }
  }

 private:
  int child_with_vertex(int parent, int vertex) {
    for (int c : nodes[static_cast<std::size_t>(parent)].children) {
      if (nodes[static_cast<std::size_t>(c)].vertex == vertex) return c;
    }
    nodes.push_back({vertex, {}});
    const int added = static_cast<int>(nodes.size()) - 1;
    nodes[static_cast<std::size_t>(parent)].children.push_back(added);
    return added;
  }
};

double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

void measure(PathSegment& segment, const VoronoiGraph& graph) {
  std::vector<double> radii;
  for (std::size_t i = 1; i < segment.vertices.size(); ++i) {
    const auto a = static_cast<std::size_t>(segment.vertices[i - 1]);
    const auto b = static_cast<std::size_t>(segment.vertices[i]);
    segment.length_mm += distance_mm(graph.positions_mm[a], graph.positions_mm[b]);
    radii.push_back(graph.radius_mm[b]);
  }
  segment.radius_mm = median(std::move(radii));
}

double summed_length(const std::vector<PathSegment>& segments, const std::vector<bool>& chosen) {
  double length_mm = 0.0;
  for (std::size_t s = 0; s < segments.size(); ++s) {
    if (chosen[s]) length_mm += segments[s].length_mm;
  }
  return length_mm;
}

// The widest segment at least min_length_radii of its radius long, or -1.
int widest_vessel(const std::vector<PathSegment>& segments, const TrunkOptions& options) {
  int widest = -1;
  for (std::size_t s = 0; s < segments.size(); ++s) {
    const PathSegment& segment = segments[s];
    if (segment.length_mm < options.min_length_radii * segment.radius_mm) continue;
    if (widest < 0 || segment.radius_mm > segments[static_cast<std::size_t>(widest)].radius_mm)
      widest = static_cast<int>(s);
  }
  return widest;
}

}  // namespace

std::vector<PathSegment> path_segments(const VoronoiGraph& graph,
                                       const std::vector<std::vector<int>>& paths) {
  const PathTrie trie(paths);
  std::vector<PathSegment> segments;
  std::vector<int> segment_ending_at(trie.nodes.size(), -1);
  // Depth first from the source; a segment runs from a branch point (or the source) down to the next.
  std::vector<std::pair<int, int>> starts{{0, -1}};  // (node, segment ending there)
  while (!starts.empty()) {
    const auto [from, parent] = starts.back();
    starts.pop_back();
    for (int child : trie.nodes[static_cast<std::size_t>(from)].children) {
      PathSegment segment;
      segment.parent = parent;
      segment.vertices = {trie.nodes[static_cast<std::size_t>(from)].vertex};
      int at = child;
      segment.vertices.push_back(trie.nodes[static_cast<std::size_t>(at)].vertex);
      while (trie.nodes[static_cast<std::size_t>(at)].children.size() == 1) {
        at = trie.nodes[static_cast<std::size_t>(at)].children.front();
        segment.vertices.push_back(trie.nodes[static_cast<std::size_t>(at)].vertex);
      }
      measure(segment, graph);
      segment_ending_at[static_cast<std::size_t>(at)] = static_cast<int>(segments.size());
      starts.emplace_back(at, static_cast<int>(segments.size()));
      segments.push_back(std::move(segment));
    }
  }
  for (std::size_t p = 0; p < trie.path_nodes.size(); ++p) {
    for (int node : trie.path_nodes[p]) {
      const int s = segment_ending_at[static_cast<std::size_t>(node)];
      if (s >= 0) segments[static_cast<std::size_t>(s)].paths.push_back(p);
    }
  }
  return segments;
}

TrunkInlet trunk_inlet(const VoronoiGraph& graph, const std::vector<std::vector<int>>& paths,
                       const std::vector<int>& tip_vertex, const TrunkOptions& options) {
  TrunkInlet result;
  const std::vector<PathSegment> segments = path_segments(graph, paths);
  const int trunk = widest_vessel(segments, options);
  if (trunk < 0) return result;
  const PathSegment& w = segments[static_cast<std::size_t>(trunk)];
  result.trunk_radius_mm = w.radius_mm;
  result.trunk_length_mm = w.length_mm;
  result.trunk_middle_mm = graph.positions_mm[static_cast<std::size_t>(w.vertices[w.vertices.size() / 2])];

  // Segments are listed parents first, so one pass marks everything beyond the trunk.
  std::vector<bool> beyond(segments.size(), false), behind(segments.size(), false);
  for (std::size_t s = 0; s < segments.size(); ++s) {
    const int parent = segments[s].parent;
    beyond[s] = parent >= 0 && (parent == trunk || beyond[static_cast<std::size_t>(parent)]);
    behind[s] = static_cast<int>(s) != trunk && !beyond[s];
  }
  const double beyond_mm = summed_length(segments, beyond);
  const double behind_mm = summed_length(segments, behind);
  result.total_length_mm = beyond_mm + behind_mm + w.length_mm;
  const double most_left_out_mm = options.max_tributary_share * result.total_length_mm;

  if (behind_mm <= beyond_mm) {
    // The tree lies beyond the trunk: the inlet belongs at its near end, and what lies behind it (the
    // bulge or branches the first inlet sat in) is left out.
    if (w.parent < 0 || behind_mm > most_left_out_mm) return result;
    result.inlet_vertex = w.vertices.front();
    for (std::size_t p = 0; p < paths.size(); ++p) {
      if (std::find(w.paths.begin(), w.paths.end(), p) == w.paths.end()) result.left_out.push_back(p);
    }
    result.left_out_length_mm = behind_mm;
  } else {
    const bool ends_in_a_tip = beyond_mm == 0.0;
    if (!ends_in_a_tip && beyond_mm > most_left_out_mm) return result;
    // A trunk ending in a tip is entered there; otherwise at its far end, where its tributaries join.
    result.inlet_vertex = ends_in_a_tip ? tip_vertex[w.paths.front()] : w.vertices.back();
    result.left_out = w.paths;
    result.left_out_length_mm = beyond_mm;
    result.first_inlet_is_outlet = true;
  }
  result.moves = result.inlet_vertex >= 0 && result.inlet_vertex != segments.front().vertices.front();
  return result;
}

}  // namespace hepaflow
