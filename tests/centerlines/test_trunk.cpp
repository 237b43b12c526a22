// The trunk check of the automatic inlet (centerlines/trunk.h) on paths laid out by hand, where the
// trunk, its ends and its tributaries are known: a first inlet in the bulge at the far end of the
// trunk (an atlas portal vein's hub), the right inlet already, a trunk ending in a tip, and a trunk
// whose far side holds too much of the tree to be left out.
#include <gtest/gtest.h>

#include <vector>

#include "centerlines/trunk.h"

namespace hepaflow {
namespace {

// Vertices laid out 1 mm apart along straight runs; each run continues from a vertex already placed.
class Skeleton {
 public:
  // A start vertex at `at` (radius `radius_mm`).
  int start(const Point3& at, double radius_mm) { return add(at, radius_mm); }

  // A run of `length_mm` vertices from vertex `from` in direction `unit`, radius `radius_mm`; its
  // vertices, `from` first.
  std::vector<int> run(int from, const Point3& unit, int length_mm, double radius_mm) {
    std::vector<int> vertices{from};
    Point3 at = graph_.positions_mm[static_cast<std::size_t>(from)];
    for (int i = 0; i < length_mm; ++i) {
      for (int a = 0; a < 3; ++a) at[static_cast<std::size_t>(a)] += unit[static_cast<std::size_t>(a)];
      vertices.push_back(add(at, radius_mm));
    }
    return vertices;
  }

  const VoronoiGraph& graph() const { return graph_; }

 private:
  int add(const Point3& at, double radius_mm) {
    graph_.positions_mm.push_back(at);
    graph_.radius_mm.push_back(radius_mm);
    return static_cast<int>(graph_.positions_mm.size()) - 1;
  }
  VoronoiGraph graph_;
};

std::vector<int> joined(std::vector<int> a, const std::vector<int>& b) {
  a.insert(a.end(), b.begin() + 1, b.end());  // b starts where a ends
  return a;
}

constexpr Point3 kPlusX{1, 0, 0}, kMinusX{-1, 0, 0}, kPlusY{0, 1, 0}, kMinusY{0, -1, 0};

// The liver side from the hub: a 60 mm branch of radius 3 forking into two 40 mm branches of radius 2.
struct LiverSide {
  std::vector<int> to_first, to_second;
};
LiverSide liver_side(Skeleton& s, int hub) {
  const std::vector<int> stem = s.run(hub, kPlusY, 60, 3.0);
  return {joined(stem, s.run(stem.back(), kPlusX, 40, 2.0)),
          joined(stem, s.run(stem.back(), kMinusX, 40, 2.0))};
}

std::vector<int> line_ends(const std::vector<std::vector<int>>& paths) {
  std::vector<int> ends;
  for (const auto& p : paths) ends.push_back(p.back());
  return ends;
}

TEST(TrunkInlet, AFirstInletAtTheTrunksFarEndMovesToWhereItsTributariesJoin) {
  // Hub → liver (140 mm of line); hub → trunk 30 mm of radius 5 → confluence → two 5 mm stubs.
  Skeleton s;
  const int hub = s.start({0, 0, 0}, 4.0);
  const LiverSide liver = liver_side(s, hub);
  const std::vector<int> trunk = s.run(hub, kMinusX, 30, 5.0);
  const int confluence = trunk.back();
  const std::vector<std::vector<int>> paths = {liver.to_first, liver.to_second,
                                               joined(trunk, s.run(confluence, kPlusY, 5, 3.0)),
                                               joined(trunk, s.run(confluence, kMinusY, 5, 3.0))};
  const TrunkInlet moved = trunk_inlet(s.graph(), paths, line_ends(paths), TrunkOptions{});
  ASSERT_TRUE(moved.moves);
  EXPECT_EQ(moved.inlet_vertex, confluence);
  EXPECT_EQ(moved.left_out, (std::vector<std::size_t>{2, 3}));
  EXPECT_TRUE(moved.first_inlet_is_outlet);
  EXPECT_DOUBLE_EQ(moved.trunk_radius_mm, 5.0);
  EXPECT_NEAR(moved.trunk_length_mm, 30.0, 1e-9);
  EXPECT_NEAR(moved.left_out_length_mm, 10.0, 1e-9);
  EXPECT_NEAR(moved.total_length_mm, 180.0, 1e-9);
}

TEST(TrunkInlet, AnInletAtTheTrunksNearEndStays) {
  // From the trunk's free end: 30 mm of radius 5 to the hub, then the liver side.
  Skeleton s;
  const int inlet = s.start({-30, 0, 0}, 5.0);
  const std::vector<int> trunk = s.run(inlet, kPlusX, 30, 5.0);
  const LiverSide liver = liver_side(s, trunk.back());
  const std::vector<std::vector<int>> paths = {joined(trunk, liver.to_first), joined(trunk, liver.to_second)};
  EXPECT_FALSE(trunk_inlet(s.graph(), paths, line_ends(paths), TrunkOptions{}).moves);
}

TEST(TrunkInlet, ATrunkEndingInATipIsEnteredThere) {
  Skeleton s;
  const int hub = s.start({0, 0, 0}, 4.0);
  const LiverSide liver = liver_side(s, hub);
  const std::vector<int> trunk = s.run(hub, kMinusX, 30, 5.0);
  const std::vector<std::vector<int>> paths = {liver.to_first, liver.to_second, trunk};
  std::vector<int> ends = line_ends(paths);
  ends[2] = trunk[trunk.size() - 3];  // the line to a closed end stops short of the tip
  const TrunkInlet moved = trunk_inlet(s.graph(), paths, ends, TrunkOptions{});
  ASSERT_TRUE(moved.moves);
  EXPECT_EQ(moved.inlet_vertex, ends[2]);
  EXPECT_EQ(moved.left_out, (std::vector<std::size_t>{2}));  // the tip's own line: it is the inlet now
  EXPECT_TRUE(moved.first_inlet_is_outlet);
}

TEST(TrunkInlet, ATrunkWhoseFarSideHoldsMoreThanTheShareStays) {
  // The same as the first case with 50 mm "stubs": 100 of 270 mm (37%) beyond the trunk, more than the
  // 20% that may be left out, so they are branches of the tree, not tributaries.
  Skeleton s;
  const int hub = s.start({0, 0, 0}, 4.0);
  const LiverSide liver = liver_side(s, hub);
  const std::vector<int> trunk = s.run(hub, kMinusX, 30, 5.0);
  const std::vector<std::vector<int>> paths = {liver.to_first, liver.to_second,
                                               joined(trunk, s.run(trunk.back(), kPlusY, 50, 3.0)),
                                               joined(trunk, s.run(trunk.back(), kMinusY, 50, 3.0))};
  EXPECT_FALSE(trunk_inlet(s.graph(), paths, line_ends(paths), TrunkOptions{}).moves);
  TrunkOptions generous;
  generous.max_tributary_share = 0.5;
  EXPECT_TRUE(trunk_inlet(s.graph(), paths, line_ends(paths), generous).moves);
}

TEST(TrunkInlet, PathSegmentsSplitAtBranchPoints) {
  Skeleton s;
  const int hub = s.start({0, 0, 0}, 4.0);
  const LiverSide liver = liver_side(s, hub);
  const std::vector<PathSegment> segments = path_segments(s.graph(), {liver.to_first, liver.to_second});
  ASSERT_EQ(segments.size(), 3U);  // the stem, then its two branches
  EXPECT_EQ(segments[0].parent, -1);
  EXPECT_NEAR(segments[0].length_mm, 60.0, 1e-9);
  EXPECT_DOUBLE_EQ(segments[0].radius_mm, 3.0);
  EXPECT_EQ(segments[0].paths, (std::vector<std::size_t>{0, 1}));
  for (std::size_t b = 1; b < 3; ++b) {
    EXPECT_EQ(segments[b].parent, 0);
    EXPECT_NEAR(segments[b].length_mm, 40.0, 1e-9);
    EXPECT_EQ(segments[b].paths.size(), 1U);
  }
}

}  // namespace
}  // namespace hepaflow
