// Small edits of a vessel tree that keep it a tree: dropping vessels and merging vessels in series.
// Ids stay dense (0..n-1, in the previous order); parents and children are rewritten to match.
#pragma once

#include <set>
#include <vector>

#include "graph/network.h"

namespace hepaflow {

// The network without the vessels in `removed` (each removed vessel's subtree must be removed too;
// the caller ensures it). Ids are renumbered densely in the previous order.
Network without_vessels(const Network& network, const std::set<int>& removed);

// A vessel with exactly one daughter is one vessel, not two: the daughter's points are appended to
// the parent's and the daughter disappears (its children become the parent's). Repeats until no such
// vessel is left. Returns the ids, in the returned numbering, of the vessels that absorbed others,
// whose length and radii the caller must measure again.
std::vector<int> merge_series_vessels(Network& network);

// The network with each vessel of `collapsed` (never the root) folded into its parent's junction: its
// daughters become its parent's, in its place among the parent's daughters, and each is prefixed with
// its points, so that every daughter's centerline still runs from the parent's end as it was traced.
// A collapsed vessel may be the parent of another (the deeper one is folded first). Ids are
// renumbered densely in the previous order.
Network with_vessels_collapsed(const Network& network, const std::set<int>& collapsed);

// Arc length of the points, the raw mean radius and its standard deviation: the first estimate of a
// vessel's dimensions before the changepoint analysis.
void set_raw_dimensions(Vessel& vessel);

}  // namespace hepaflow
