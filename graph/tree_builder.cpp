#include "graph/tree_builder.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <unordered_map>
#include <utility>

#include "graph/tree_edit.h"
#include "pipeline/error.h"
#include "pipeline/options.h"

namespace hepaflow {
namespace {

// Points searched on either side of the arc-matched index when following one path along another.
constexpr std::size_t kSearchWindow = 8;

struct Path {
  CenterlinePolyline points;
  std::vector<double> cumulative;
};

// A path within a group, and the index on it where the group's shared part starts.
struct Member {
  std::size_t path_idx = 0;
  std::size_t start_idx = 0;
};

struct Separation {
  double arc = 0.0;             // along the leaving path from its start to where it left
  std::size_t diverge_idx = 0;  // last point of the leaving path that still ran with the other
  bool separated = false;       // false: ran together to the end (or to the arc limit)
};

struct PairSeparation {
  double arc = 0.0;
  Eigen::Vector3d junction = Eigen::Vector3d::Zero();
};

std::string format_point(const Eigen::Vector3d& p) {
  std::ostringstream text;
  text.precision(4);
  text << "(" << p.x() << ", " << p.y() << ", " << p.z() << ")";
  return text.str();
}

class Builder {
 public:
  Builder(const std::vector<CenterlinePolyline>& paths, LengthUnit unit, const TreeBuildOptions& options,
          const std::filesystem::path& file)
      : options_(options), file_(file) {
    for (const CenterlinePolyline& points : paths) paths_.push_back({points, cumulative_arc_length(points)});
    network_.length_unit = unit;
  }

  BuiltTree build() {
    std::vector<Member> all;
    for (std::size_t i = 0; i < paths_.size(); ++i) all.push_back({i, 0});
    build_group(all, std::nullopt);
    for (int id : merge_series_vessels(network_))
      set_raw_dimensions(network_.vessels[static_cast<std::size_t>(id)]);
    BuiltTree built;
    built.network = renumber_breadth_first(network_, file_);
    validate_network(built.network, file_);
    built.removals = removals_;
    return built;
  }

 private:
  double ratio_to(const Path& other, const Eigen::Vector3d& p, std::size_t hint_idx,
                  NearestOnPolyline* nearest_out = nullptr) const {
    const NearestOnPolyline nearest = nearest_on_polyline_near(other.points, p, hint_idx, kSearchWindow);
    if (nearest_out != nullptr) *nearest_out = nearest;
    return nearest.distance / nearest.radius;
  }

  std::size_t arc_matched_idx(const Path& path, std::size_t start_idx, double arc) const {
    return index_at_arc(path.cumulative, path.cumulative[start_idx] + arc);
  }

  // Where path `a` leaves the inscribed spheres of path `b`, both followed from their group start;
  // searched up to `max_arc` along `a`.
  Separation leave(const Member& a, const Member& b, double max_arc) {
    const Path& pa = paths_[a.path_idx];
    const Path& pb = paths_[b.path_idx];
    Separation result;
    result.diverge_idx = a.start_idx;
    std::size_t k = a.start_idx;
    while (k < pa.points.size()) {
      const double arc = pa.cumulative[k] - pa.cumulative[a.start_idx];
      if (arc > max_arc) break;
      NearestOnPolyline nearest;
      const double ratio =
          ratio_to(pb, position_of(pa.points[k]), arc_matched_idx(pb, b.start_idx, arc), &nearest);
      if (ratio <= options_.divergence_fraction) result.diverge_idx = k;
      if (ratio > options_.sphere_fraction) {
        const std::optional<std::size_t> rejoin_idx = rejoins(a, b, k, nearest.radius);
        if (rejoin_idx) {
          record_cycle(position_of(pa.points[k]), pa.cumulative[*rejoin_idx] - pa.cumulative[k],
                       nearest.radius);
          k = *rejoin_idx;
          continue;
        }
        result.arc = arc;
        result.separated = true;
        return result;
      }
      ++k;
    }
    result.arc = pa.cumulative.back() - pa.cumulative[a.start_idx];
    return result;
  }

  // Whether `a`, having left `b` at index `exit_idx`, comes back inside it within cycle_max_radii
  // radii and then runs with it for at least one radius: the index where it is back, if so.
  std::optional<std::size_t> rejoins(const Member& a, const Member& b, std::size_t exit_idx,
                                     double radius) const {
    const Path& pa = paths_[a.path_idx];
    const Path& pb = paths_[b.path_idx];
    const double max_loop = options_.cycle_max_radii * radius;
    for (std::size_t j = exit_idx + 1; j < pa.points.size(); ++j) {
      const double loop = pa.cumulative[j] - pa.cumulative[exit_idx];
      if (loop > max_loop) return std::nullopt;
      const double arc = pa.cumulative[j] - pa.cumulative[a.start_idx];
      NearestOnPolyline nearest;
      if (ratio_to(pb, position_of(pa.points[j]), arc_matched_idx(pb, b.start_idx, arc), &nearest) >
          options_.sphere_fraction) {
        continue;
      }
      // Back inside; a loop only if they then keep together for a radius (and b has not ended).
      bool together = true;
      std::size_t m = j;
      for (; m < pa.points.size() && pa.cumulative[m] - pa.cumulative[j] <= radius; ++m) {
        const double arc_m = pa.cumulative[m] - pa.cumulative[a.start_idx];
        NearestOnPolyline near_m;
        const double ratio =
            ratio_to(pb, position_of(pa.points[m]), arc_matched_idx(pb, b.start_idx, arc_m), &near_m);
        const bool at_end_of_b = near_m.segment_idx + 2 >= pb.points.size() && near_m.t >= 1.0;
        if (ratio > options_.sphere_fraction || at_end_of_b) {
          together = false;
          break;
        }
      }
      if (together && m < pa.points.size()) return j;
    }
    return std::nullopt;
  }

  void record_cycle(const Eigen::Vector3d& where, double loop_length, double radius) {
    for (const auto& [position, r] : cycles_) {
      if ((position - where).norm() <= 2.0 * std::max(r, radius)) return;
    }
    cycles_.emplace_back(where, radius);
    std::ostringstream text;
    text.precision(4);
    text << "tiny cycle at " << format_point(where) << ": two centerlines part for " << loop_length << " "
         << length_unit_name(network_.length_unit) << " (radius " << radius
         << ") and rejoin; removed, they stay one vessel";
    removals_.push_back(text.str());
  }

  PairSeparation separate(const Member& a, const Member& b, double max_arc) {
    const Separation ab = leave(a, b, max_arc);
    const Separation ba = leave(b, a, max_arc);
    PairSeparation result;
    if (ab.arc <= ba.arc) {
      result.arc = ab.arc;
      result.junction = position_of(paths_[a.path_idx].points[ab.diverge_idx]);
    } else {
      result.arc = ba.arc;
      result.junction = position_of(paths_[b.path_idx].points[ba.diverge_idx]);
    }
    return result;
  }

  // The arc of `member`'s path from its start in the group to its end.
  double remaining_arc(const Member& member) const {
    const Path& path = paths_[member.path_idx];
    return path.cumulative.back() - path.cumulative[member.start_idx];
  }

  // Adds each leaving path to the first daughter (past the reference's) whose first path it still
  // runs with beyond merge_arc, or makes it a daughter of its own. No pair runs together farther than
  // its shorter path reaches (leave() never says more), so a path that ends within merge_arc joins no
  // daughter and takes in no path: it is compared with none. Without that, the paths of a centerline
  // file whose many lines end together (duplicated lines, a comb of stubs at one junction) were each
  // compared with every daughter made so far, quadratic in the number of lines.
  void group_leaving(const std::vector<Member>& group, const std::vector<std::size_t>& leaving,
                     double merge_arc, std::vector<std::vector<Member>>& daughters) {
    std::vector<std::size_t> open_daughters;  // those whose first path reaches beyond merge_arc
    for (std::size_t i : leaving) {
      const Member& member = group[i];
      if (remaining_arc(member) <= merge_arc) {
        daughters.push_back({member});
        continue;
      }
      const std::optional<std::size_t> joined =
          daughter_running_with(member, open_daughters, merge_arc, daughters);
      if (joined) {
        daughters[*joined].push_back(member);
      } else {
        open_daughters.push_back(daughters.size());
        daughters.push_back({member});
      }
    }
  }

  // The first of `candidates` whose first path runs with `member` beyond merge_arc.
  std::optional<std::size_t> daughter_running_with(const Member& member,
                                                   const std::vector<std::size_t>& candidates,
                                                   double merge_arc,
                                                   const std::vector<std::vector<Member>>& daughters) {
    for (std::size_t d : candidates) {
      if (separate(daughters[d].front(), member, merge_arc).arc > merge_arc) return d;
    }
    return std::nullopt;
  }

  // The index on `member`'s path nearest to `point`, not before its start.
  std::size_t index_near(const Member& member, const Eigen::Vector3d& point, double arc_hint) const {
    const Path& path = paths_[member.path_idx];
    const NearestOnPolyline nearest = nearest_on_polyline_near(
        path.points, point, arc_matched_idx(path, member.start_idx, arc_hint), kSearchWindow);
    std::size_t idx = nearest.t < 0.5 ? nearest.segment_idx : nearest.segment_idx + 1;
    idx = std::min(idx, path.points.size() - 1);
    return std::max(idx, member.start_idx);
  }

  int add_vessel(CenterlinePolyline points, std::optional<int> parent) {
    Vessel vessel;
    vessel.id = static_cast<int>(network_.vessels.size());
    vessel.parent = parent;
    vessel.points = std::move(points);
    set_raw_dimensions(vessel);
    if (parent) network_.vessels[static_cast<std::size_t>(*parent)].children.push_back(vessel.id);
    network_.vessels.push_back(std::move(vessel));
    return network_.vessels.back().id;
  }

  void add_terminal(const Member& member, std::optional<int> parent) {
    const Path& path = paths_[member.path_idx];
    CenterlinePolyline points = slice(path.points, member.start_idx, path.points.size() - 1);
    if (points.size() >= 2 && arc_length(points) > 0.0) {
      add_vessel(std::move(points), parent);
      return;
    }
    removals_.push_back(
        "centerline " + std::to_string(member.path_idx) + " ends where it leaves the others at " +
        format_point(position_of(path.points.back())) + " (a duplicate path): removed, it adds no vessel");
  }

  // More daughters than max_daughters at one junction are branches parting in turn that a bulb or a
  // thick slice brought within junction_merge_radii of each other. The leaving daughters are ordered
  // by where they leave the reference; those past the widest gap between consecutive leavings (among
  // the splits that keep at most max_daughters here) go back to the reference's daughter and leave it
  // at a junction of their own downstream, so that the vessel between the two junctions is as long as
  // the paths allow. Paths ending within merge_arc are stubs, not branches (they end at the junction
  // and are removed as duplicates or spurs): they neither count nor move, which also keeps a comb of
  // stubs linear. Returns whether any daughter went back.
  bool defer_late_daughters(const std::vector<Member>& group, const std::vector<PairSeparation>& from_ref,
                            double merge_arc, std::vector<std::vector<Member>>& daughters) const {
    if (options_.max_daughters <= 0 || daughters.size() <= static_cast<std::size_t>(options_.max_daughters))
      return false;
    const auto is_stub = [&](const std::vector<Member>& daughter) {
      return std::all_of(daughter.begin(), daughter.end(),
                         [&](const Member& m) { return remaining_arc(m) <= merge_arc; });
    };
    const auto n_branches =
        static_cast<std::size_t>(1 + std::count_if(daughters.begin() + 1, daughters.end(),
                                                   [&](const auto& d) { return !is_stub(d); }));
    if (n_branches <= static_cast<std::size_t>(options_.max_daughters)) return false;
    std::unordered_map<std::size_t, double> leaves_at;  // path -> arc where it leaves the reference
    for (std::size_t i = 1; i < group.size(); ++i) leaves_at[group[i].path_idx] = from_ref[i].arc;
    std::vector<std::vector<Member>> kept{std::move(daughters.front())};
    std::vector<std::pair<double, std::vector<Member>>> leaving;
    for (std::size_t d = 1; d < daughters.size(); ++d) {
      if (is_stub(daughters[d])) {
        kept.push_back(std::move(daughters[d]));
        continue;
      }
      double first = std::numeric_limits<double>::infinity();
      for (const Member& member : daughters[d]) first = std::min(first, leaves_at.at(member.path_idx));
      leaving.emplace_back(first, std::move(daughters[d]));
    }
    std::stable_sort(leaving.begin(), leaving.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    const std::size_t max_kept = static_cast<std::size_t>(options_.max_daughters) - 1;
    std::size_t n_kept = 1;
    double widest_gap = -1.0;
    for (std::size_t j = 1; j <= max_kept; ++j) {
      const double gap = leaving[j].first - leaving[j - 1].first;
      if (gap > widest_gap) {
        widest_gap = gap;
        n_kept = j;
      }
    }
    for (std::size_t j = 0; j < leaving.size(); ++j) {
      std::vector<Member>& into = j < n_kept ? kept.emplace_back() : kept.front();
      into.insert(into.end(), leaving[j].second.begin(), leaving[j].second.end());
    }
    daughters = std::move(kept);
    return true;
  }

  // `needs_trunk`: the group holds daughters deferred from the junction at its start
  // (defer_late_daughters), which must leave at a junction of their own, past a trunk of at least one
  // segment, even where they diverged from the reference before that junction.
  void build_group(const std::vector<Member>& group, std::optional<int> parent, bool needs_trunk = false) {
    if (group.size() == 1) return add_terminal(group.front(), parent);
    const Member& ref = group.front();
    const Path& ref_path = paths_[ref.path_idx];
    const double unlimited = std::numeric_limits<double>::infinity();

    std::vector<PairSeparation> from_ref(group.size());
    std::size_t first_idx = 1;
    for (std::size_t i = 1; i < group.size(); ++i) {
      from_ref[i] = separate(ref, group[i], unlimited);
      if (from_ref[i].arc < from_ref[first_idx].arc) first_idx = i;
    }
    const double s_min = from_ref[first_idx].arc;
    const double junction_radius = ref_path.points[arc_matched_idx(ref_path, ref.start_idx, s_min)].radius;
    const double merge_arc = s_min + options_.junction_merge_radii * junction_radius;

    // The paths staying with the reference form one daughter; those leaving near the first
    // separation are grouped by whether they still run together past the junction.
    std::vector<std::vector<Member>> daughters{{ref}};
    std::vector<std::size_t> leaving;
    for (std::size_t i = 1; i < group.size(); ++i) {
      if (from_ref[i].arc > merge_arc) {
        daughters.front().push_back(group[i]);
      } else {
        leaving.push_back(i);
      }
    }
    group_leaving(group, leaving, merge_arc, daughters);
    const bool deferred = defer_late_daughters(group, from_ref, merge_arc, daughters);

    Eigen::Vector3d junction = from_ref[first_idx].junction;
    std::size_t ref_junction_idx = index_near(ref, junction, s_min);
    if (needs_trunk && ref_junction_idx == ref.start_idx && ref.start_idx + 1 < ref_path.points.size()) {
      ref_junction_idx = std::max(arc_matched_idx(ref_path, ref.start_idx, s_min), ref.start_idx + 1);
      junction = position_of(ref_path.points[ref_junction_idx]);
    }
    CenterlinePolyline trunk = slice(ref_path.points, ref.start_idx, ref_junction_idx);
    std::optional<int> attach = parent;
    if (trunk.size() >= 2 && arc_length(trunk) > 0.0) {
      attach = add_vessel(std::move(trunk), parent);
    } else if (!parent) {
      throw Error(file_, "lines",
                  "the centerlines separate right at the inlet " + format_point(junction) +
                      ": there is no common trunk to be the root vessel (are they from one inlet?)");
    }
    const double junction_arc = ref_path.cumulative[ref_junction_idx] - ref_path.cumulative[ref.start_idx];
    for (std::size_t d = 0; d < daughters.size(); ++d) {
      for (Member& member : daughters[d]) member.start_idx = index_near(member, junction, junction_arc);
      build_group(daughters[d], attach, d == 0 && deferred);
    }
  }

  std::vector<Path> paths_;
  TreeBuildOptions options_;
  std::filesystem::path file_;
  Network network_;
  std::vector<std::string> removals_;
  std::vector<std::pair<Eigen::Vector3d, double>> cycles_;
};

}  // namespace

void TreeBuildOptions::check() const {
  require_option(sphere_fraction > 0.0, "sphere_fraction", "must be positive");
  require_option(divergence_fraction > 0.0 && divergence_fraction < sphere_fraction, "divergence_fraction",
                 "must be positive and below {sphere_fraction}");
  require_option(junction_merge_radii >= 0.0, "junction_merge_radii", "must be zero or positive");
  require_option(cycle_max_radii >= 0.0, "cycle_max_radii", "must be zero or positive");
  require_option(max_daughters == 0 || max_daughters >= 2, "junction_max_daughters",
                 "must be 0 or at least 2");
}

BuiltTree build_tree(const std::vector<CenterlinePolyline>& paths, LengthUnit length_unit,
                     const TreeBuildOptions& options, const std::filesystem::path& file) {
  options.check();
  require(!paths.empty(), file, "lines", "no centerlines");
  for (std::size_t i = 0; i < paths.size(); ++i) {
    require(paths[i].size() >= 2, file, "line " + std::to_string(i), "has fewer than two points");
  }
  return Builder(paths, length_unit, options, file).build();
}

}  // namespace hepaflow
