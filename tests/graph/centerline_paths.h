// The centerline stage's result as the graph stage's input paths (one per outlet, from the inlet),
// for tests that chain the two in memory.
#pragma once

#include <vector>

#include "centerlines/centerlines.h"
#include "graph/centerline_io.h"

namespace hepaflow::test {

inline std::vector<CenterlinePolyline> graph_paths(const CenterlineResult& result) {
  std::vector<CenterlinePolyline> paths;
  for (const Centerline& c : result.centerlines) {
    CenterlinePolyline path;
    for (std::size_t i = 0; i < c.line.size(); ++i)
      path.push_back({c.line.points_mm[i], c.line.radius_mm[i]});
    paths.push_back(std::move(path));
  }
  return paths;
}

}  // namespace hepaflow::test
