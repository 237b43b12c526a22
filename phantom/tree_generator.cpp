#include "phantom/tree_generator.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <numbers>

#include "phantom/random.h"

namespace hepaflow {
namespace {

using Eigen::Vector3d;

constexpr double kDegree = std::numbers::pi / 180.0;

struct GrownVessel {
  std::vector<Vector3d> points_mm;
  std::vector<double> radii_mm;
  int parent_idx = -1;
  std::vector<int> children_idx;
  Vector3d plane_normal;  // normal of the plane its daughters branch in
};

// Rodrigues' rotation of `v` about the unit vector `axis` by `angle` (right-handed).
Vector3d rotate(const Vector3d& v, const Vector3d& axis, double angle) {
  return v * std::cos(angle) + axis.cross(v) * std::sin(angle) + axis * axis.dot(v) * (1.0 - std::cos(angle));
}

// The part of `v` perpendicular to the unit vector `t`, normalised; `fallback` when that part vanishes.
Vector3d perpendicular_part(const Vector3d& v, const Vector3d& t, const Vector3d& fallback) {
  const Vector3d p = v - t * t.dot(v);
  return p.norm() > 1e-9 ? Vector3d(p.normalized()) : fallback;
}

Vector3d any_perpendicular(const Vector3d& t) {
  const Vector3d helper = std::abs(t.x()) < 0.9 ? Vector3d::UnitX() : Vector3d::UnitY();
  return t.cross(helper).normalized();
}

// A cubic Bezier curve leaving `start` along the unit tangent `t0` and ending with the tangent turned
// by `bend_rad` towards the unit vector `towards` (perpendicular to t0), with chord `length_mm`; sampled
// at equal arc-length steps of at most `spacing_mm`, radius linear in arc length from r_in to r_out.
void bent_curve(const Vector3d& start, const Vector3d& t0, const Vector3d& towards, double bend_rad,
                double length_mm, double r_in_mm, double r_out_mm, double spacing_mm,
                std::vector<Vector3d>& points, std::vector<double>& radii) {
  const Vector3d t1 = rotate(t0, t0.cross(towards).normalized(), bend_rad);
  const Vector3d& p0 = start;
  const Vector3d p3 = start + length_mm * (t0 + t1).normalized();
  const Vector3d p1 = p0 + t0 * (length_mm / 3.0);
  const Vector3d p2 = p3 - t1 * (length_mm / 3.0);
  const int n_dense = std::max(256, static_cast<int>(std::ceil(length_mm / 0.01)));
  std::vector<Vector3d> dense(n_dense + 1);
  std::vector<double> arc(n_dense + 1, 0.0);
  for (int i = 0; i <= n_dense; ++i) {
    const double u = static_cast<double>(i) / n_dense;
    const double v = 1.0 - u;
    dense[i] = v * v * v * p0 + 3.0 * v * v * u * p1 + 3.0 * v * u * u * p2 + u * u * u * p3;
    if (i > 0) arc[i] = arc[i - 1] + (dense[i] - dense[i - 1]).norm();
  }
  const double total_mm = arc.back();
  const int n_steps = std::max(4, static_cast<int>(std::ceil(total_mm / spacing_mm)));
  points.assign(1, p0);
  radii.assign(1, r_in_mm);
  int j = 0;
  for (int k = 1; k <= n_steps; ++k) {
    const double s = total_mm * k / n_steps;
    if (k == n_steps) {
      points.push_back(p3);
    } else {
      while (arc[j + 1] < s) ++j;
      const double f = (s - arc[j]) / (arc[j + 1] - arc[j]);
      points.emplace_back(dense[j] + f * (dense[j + 1] - dense[j]));
    }
    radii.push_back(r_in_mm + (r_out_mm - r_in_mm) * static_cast<double>(k) / n_steps);
  }
}

double murray_angle_rad(double r0, double ri) {
  const double r_rest = std::cbrt(std::max(r0 * r0 * r0 - ri * ri * ri, 0.0));
  const double c = (std::pow(r0, 4) + std::pow(ri, 4) - std::pow(r_rest, 4)) / (2.0 * r0 * r0 * ri * ri);
  // Keep daughters apart from the parent's axis and from going backwards.
  return std::clamp(std::acos(std::clamp(c, -1.0, 1.0)), 20.0 * kDegree, 80.0 * kDegree);
}

class TreeGrower {
 public:
  TreeGrower(const TreeSpec& spec, const Anatomy& anatomy, const TubeIndex& other, const Clearances& c,
             std::uint64_t seed)
      : spec_(spec), anatomy_(anatomy), other_(other), clearances_(c), random_(seed) {}

  std::optional<Network> grow(std::string& failure) {
    if (!place_root(failure)) return std::nullopt;
    std::deque<int> queue{0};
    while (!queue.empty()) {
      const int idx = queue.front();
      queue.pop_front();
      if (!split(idx, failure)) return std::nullopt;
      for (int child : vessels_[idx].children_idx) queue.push_back(child);
    }
    return to_network();
  }

 private:
  double draw_length_mm(double r_in_mm) {
    return spec_.length_scale * r_in_mm * random_.uniform(spec_.length_ratio_min, spec_.length_ratio_max);
  }
  double shortest_mm(double r_in_mm) const { return std::max(spec_.min_length_mm, 2.0 * r_in_mm); }

  // Direction in which a vessel leaving `start` along `t` bends: towards the liver's interior as seen
  // from halfway along, mixed with a random sideways component.
  Vector3d bend_direction(const Vector3d& start, const Vector3d& t, double length_mm) {
    const Vector3d inward = anatomy_.liver_inward_mm(start + 0.5 * length_mm * t);
    const Vector3d side = rotate(any_perpendicular(t), t, random_.uniform(0.0, 2.0 * std::numbers::pi));
    return perpendicular_part(perpendicular_part(inward, t, side) + 0.7 * side, t, side);
  }

  // Whether the candidate fits: inside the liver with the margin, clear of the other trees, and clear
  // of this tree's vessels (siblings placed in this split included) except the parent and siblings
  // within `exempt_mm` of the junction, where they necessarily meet. The end of the candidate must
  // still not overlap a sibling, however near the junction: two short siblings leaving 20 degrees
  // apart would otherwise lie inside each other all along, one oval lumen that no image shows as two
  // vessels (seed 2 grew such pairs, 4.98 and 5.6 mm long with ends 1.9 mm apart at radius 1.5 mm).
  bool fits(const std::vector<Vector3d>& points, const std::vector<double>& radii, int parent_idx,
            double exempt_mm, const std::vector<int>& sibling_idx) const {
    std::vector<int> near_junction_ignored = sibling_idx;
    if (parent_idx >= 0) near_junction_ignored.push_back(parent_idx);
    const Vector3d& junction = points.front();
    for (std::size_t k = 0; k < points.size(); ++k) {
      const Vector3d& p = points[k];
      const double r = radii[k];
      if (-anatomy_.liver_distance_mm(p) < r + clearances_.liver_margin_mm) return false;
      if (!other_.is_clear(p, r, clearances_.other_tree_mm)) return false;
      const bool near_junction = parent_idx >= 0 && (p - junction).norm() < exempt_mm;
      if (!self_.is_clear(p, r, clearances_.self_mm,
                          near_junction ? near_junction_ignored : std::vector<int>{})) {
        return false;
      }
    }
    if (parent_idx >= 0 && !sibling_idx.empty()) {
      const std::vector<int> parent_only{parent_idx};
      if (!self_.is_clear(points.back(), radii.back(), 0.0, parent_only)) return false;
    }
    return true;
  }

  bool place_root(std::string& failure) {
    const double r_in = spec_.inlet_radius_mm;
    const double r_out = (1.0 - spec_.taper) * r_in;
    Vector3d start = spec_.inlet_mm;
    // Move the inlet inwards until the root's first cross-section lies inside with the margin.
    for (int step = 0;
         step < 400 && -anatomy_.liver_distance_mm(start) < r_in + clearances_.liver_margin_mm + 0.5;
         ++step) {
      start += 0.25 * anatomy_.liver_inward_mm(start);
    }
    const Vector3d t = spec_.inlet_direction.normalized();
    const double length_mm = std::max(draw_length_mm(r_in), shortest_mm(r_in));
    const double bend_rad = spec_.max_bend_rad * random_.uniform(0.3, 1.0);
    const Vector3d towards = bend_direction(start, t, length_mm);
    GrownVessel root;
    for (double factor : {1.0, 0.8, 0.64, 0.5}) {
      for (int turn = 0; turn < 12; ++turn) {
        const Vector3d b = rotate(towards, t, turn * 30.0 * kDegree);
        bent_curve(start, t, b, bend_rad, std::max(factor * length_mm, shortest_mm(r_in)), r_in, r_out,
                   spec_.point_spacing_mm, root.points_mm, root.radii_mm);
        if (fits(root.points_mm, root.radii_mm, -1, 0.0, {})) {
          root.plane_normal = perpendicular_part(any_perpendicular(t), t, any_perpendicular(t));
          commit(std::move(root));
          return true;
        }
      }
    }
    failure = spec_.name + ": the root (radius " + std::to_string(r_in) + " mm) does not fit in the liver";
    return false;
  }

  void commit(GrownVessel vessel) {
    const int idx = static_cast<int>(vessels_.size());
    for (std::size_t k = 0; k < vessel.points_mm.size(); ++k)
      self_.add(vessel.points_mm[k], vessel.radii_mm[k], idx);
    vessels_.push_back(std::move(vessel));
  }

  bool split(int parent_idx, std::string& failure) {
    const GrownVessel parent = vessels_[parent_idx];
    const double r0 = parent.radii_mm.back();
    const int n_daughters = parent_idx == 0 ? spec_.n_root_daughters : 2;
    std::vector<double> fractions(n_daughters);
    if (n_daughters == 2) {
      fractions[0] = 0.5 + spec_.asymmetry * (2.0 * random_.uniform() - 1.0);
      fractions[1] = 1.0 - fractions[0];
    } else {
      double sum = 0.0;
      for (double& w : fractions) sum += (w = 1.0 + spec_.asymmetry * (2.0 * random_.uniform() - 1.0));
      for (double& w : fractions) w /= sum;
    }
    std::vector<double> r_in(n_daughters);
    bool can_split = r0 > spec_.stop_radius_mm;
    for (int i = 0; i < n_daughters; ++i) {
      r_in[i] = r0 * std::cbrt(fractions[i]);
      if ((1.0 - spec_.taper) * r_in[i] < spec_.min_radius_mm) can_split = false;
    }
    if (!can_split) return end_here(parent_idx, failure, "");

    const std::size_t n = parent.points_mm.size();
    const Vector3d t = (parent.points_mm[n - 1] - parent.points_mm[n - 2]).normalized();
    const Vector3d normal = perpendicular_part(parent.plane_normal, t, any_perpendicular(t));
    const Vector3d binormal = t.cross(normal);
    const Vector3d junction = parent.points_mm.back();
    const double azimuth0 = random_.uniform(-0.3, 0.3);

    // Murray's angle and evenly spread azimuths, or for the root's daughters the directions to the
    // territories they supply when the spec names them.
    std::vector<double> thetas(n_daughters), azimuths(n_daughters);
    const bool aimed = parent_idx == 0 && static_cast<int>(spec_.root_targets_mm.size()) == n_daughters;
    for (int i = 0; i < n_daughters; ++i) {
      thetas[i] = murray_angle_rad(r0, r_in[i]);
      azimuths[i] = azimuth0 + 2.0 * std::numbers::pi * i / n_daughters;
      if (aimed) {
        const Vector3d aim = (spec_.root_targets_mm[i] - junction).normalized();
        thetas[i] = std::acos(std::clamp(aim.dot(t), -1.0, 1.0));
        azimuths[i] = std::atan2(aim.dot(normal), aim.dot(binormal));
      }
    }

    pending_idx_.clear();
    for (int i = 0; i < n_daughters; ++i) {
      const double theta = thetas[i];
      const double length_mm = draw_length_mm(r_in[i]);
      const double bend_rad = spec_.max_bend_rad * random_.uniform(0.3, 1.0);
      const double plane_jitter = random_.uniform(-0.4, 0.4);
      const double exempt_mm = 1.5 * (r0 + r_in[i]) + clearances_.self_mm;
      const double r_out = (1.0 - spec_.taper) * r_in[i];
      bool placed = false;
      for (double factor : {1.0, 0.75, 0.55, 0.4}) {
        for (int turn = 0; turn < 14 && !placed; ++turn) {
          // Turns of 0, +25, -25, +50, -50, ... degrees about the parent's axis.
          const int n_steps = (turn + 1) / 2;
          const double turn_rad = n_steps * 25.0 * kDegree * (turn % 2 == 1 ? 1.0 : -1.0);
          const double azimuth = azimuths[i] + turn_rad;
          const Vector3d side = std::cos(azimuth) * binormal + std::sin(azimuth) * normal;
          const Vector3d d = (std::cos(theta) * t + std::sin(theta) * side).normalized();
          const double l = std::max(factor * length_mm, shortest_mm(r_in[i]));
          GrownVessel daughter;
          bent_curve(junction, d, bend_direction(junction, d, l), bend_rad, l, r_in[i], r_out,
                     spec_.point_spacing_mm, daughter.points_mm, daughter.radii_mm);
          if (!fits(daughter.points_mm, daughter.radii_mm, parent_idx, exempt_mm, pending_idx_)) continue;
          // The daughter's own branching plane is turned about 90 degrees from its parent's.
          const Vector3d across = t.cross(side);
          daughter.plane_normal =
              rotate(perpendicular_part(d.cross(across), d, any_perpendicular(d)), d, plane_jitter);
          daughter.parent_idx = parent_idx;
          pending_idx_.push_back(static_cast<int>(vessels_.size()));
          commit(std::move(daughter));
          placed = true;
        }
        if (placed) break;
      }
      if (!placed) {
        // Undo this split's daughters: they are the last vessels added.
        const std::size_t n_keep = vessels_.size() - pending_idx_.size();
        vessels_.resize(n_keep);
        rebuild_index();
        pending_idx_.clear();
        return end_here(parent_idx, failure, " (no room for its daughters)");
      }
    }
    vessels_[parent_idx].children_idx = pending_idx_;
    pending_idx_.clear();
    return true;
  }

  // Ends the vessel as a terminal, which is allowed only if it is thin enough.
  bool end_here(int idx, std::string& failure, const std::string& why) {
    const double r_out = vessels_[idx].radii_mm.back();
    if (r_out <= spec_.max_terminal_radius_mm) return true;
    failure = spec_.name + ": vessel " + std::to_string(idx) + " (outlet radius " + std::to_string(r_out) +
              " mm) cannot end there" + why;
    return false;
  }

  void rebuild_index() {
    self_ = TubeIndex();
    for (std::size_t idx = 0; idx < vessels_.size(); ++idx) {
      const GrownVessel& v = vessels_[idx];
      for (std::size_t k = 0; k < v.points_mm.size(); ++k)
        self_.add(v.points_mm[k], v.radii_mm[k], static_cast<int>(idx));
    }
  }

  Network to_network() const {
    Network network;
    network.name = spec_.name;
    network.length_unit = LengthUnit::kMillimetre;
    network.frame = "LPS";
    for (std::size_t idx = 0; idx < vessels_.size(); ++idx) {
      const GrownVessel& g = vessels_[idx];
      Vessel v;
      v.id = static_cast<int>(idx);
      if (g.parent_idx >= 0) v.parent = g.parent_idx;
      v.children = g.children_idx;
      double mean_r = 0.0;
      for (std::size_t k = 0; k < g.points_mm.size(); ++k) {
        v.points.push_back({{g.points_mm[k].x(), g.points_mm[k].y(), g.points_mm[k].z()}, g.radii_mm[k]});
        if (k > 0) v.length += (g.points_mm[k] - g.points_mm[k - 1]).norm();
        mean_r += g.radii_mm[k];
      }
      mean_r /= static_cast<double>(g.radii_mm.size());
      double var = 0.0;
      for (double r : g.radii_mm) var += (r - mean_r) * (r - mean_r);
      v.radius_in = g.radii_mm.front();
      v.radius_out = g.radii_mm.back();
      v.radius_sd = std::sqrt(var / static_cast<double>(g.radii_mm.size()));
      network.vessels.push_back(std::move(v));
    }
    return network;
  }

  const TreeSpec& spec_;
  const Anatomy& anatomy_;
  const TubeIndex& other_;
  const Clearances& clearances_;
  PhantomRandom random_;
  std::vector<GrownVessel> vessels_;
  std::vector<int> pending_idx_;
  TubeIndex self_;
};

}  // namespace

TubeIndex::TubeIndex(double cell_mm) : cell_mm_(cell_mm) {}

Eigen::Vector3i TubeIndex::cell_of(const Eigen::Vector3d& point_mm) const {
  return (point_mm / cell_mm_).array().floor().cast<int>();
}

std::int64_t TubeIndex::key(const Eigen::Vector3i& cell) const {
  constexpr std::int64_t kOffset = 1 << 20;
  return ((cell.x() + kOffset) << 42) | ((cell.y() + kOffset) << 21) | (cell.z() + kOffset);
}

void TubeIndex::add(const Eigen::Vector3d& centre_mm, double radius_mm, int tag) {
  cells_[key(cell_of(centre_mm))].push_back(static_cast<int>(balls_.size()));
  balls_.push_back({centre_mm, radius_mm, tag});
  max_radius_mm_ = std::max(max_radius_mm_, radius_mm);
}

void TubeIndex::add_network(const Network& network, int tag_offset) {
  for (const Vessel& v : network.vessels) {
    for (const CenterlinePoint& p : v.points) {
      add(Eigen::Vector3d(p.position[0], p.position[1], p.position[2]), p.radius, v.id + tag_offset);
    }
  }
}

bool TubeIndex::is_clear(const Eigen::Vector3d& centre_mm, double radius_mm, double gap_mm,
                         const std::vector<int>& ignored_tags) const {
  if (balls_.empty()) return true;
  const double reach = radius_mm + gap_mm + max_radius_mm_;
  const Eigen::Vector3i lo = cell_of(centre_mm - Eigen::Vector3d::Constant(reach));
  const Eigen::Vector3i hi = cell_of(centre_mm + Eigen::Vector3d::Constant(reach));
  for (int x = lo.x(); x <= hi.x(); ++x) {
    for (int y = lo.y(); y <= hi.y(); ++y) {
      for (int z = lo.z(); z <= hi.z(); ++z) {
        const auto found = cells_.find(key({x, y, z}));
        if (found == cells_.end()) continue;
        for (int b : found->second) {
          const Ball& ball = balls_[b];
          if ((ball.centre_mm - centre_mm).norm() - ball.radius_mm - radius_mm >= gap_mm) continue;
          if (std::find(ignored_tags.begin(), ignored_tags.end(), ball.tag) != ignored_tags.end()) continue;
          return false;
        }
      }
    }
  }
  return true;
}

std::optional<Network> grow_tree(const TreeSpec& spec, const Anatomy& anatomy, const TubeIndex& other_trees,
                                 const Clearances& clearances, std::uint64_t seed, std::string& failure) {
  return TreeGrower(spec, anatomy, other_trees, clearances, seed).grow(failure);
}

}  // namespace hepaflow
