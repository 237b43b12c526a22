// Networks and parameter sets built in code for the solver tests (CGS units).
#pragma once

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "graph/network.h"
#include "solver/parameters.h"

namespace hepaflow::solver::testing {

// A vessel of the test networks; lengths and radii in cm, centerline along x from `x0_cm`.
inline Vessel make_vessel(int id, std::optional<int> parent, std::vector<int> children, double length_cm,
                          double radius_in_cm, double radius_out_cm, double x0_cm = 0.0) {
  Vessel v;
  v.id = id;
  v.parent = parent;
  v.children = std::move(children);
  v.length = length_cm;
  v.radius_in = radius_in_cm;
  v.radius_out = radius_out_cm;
  v.points = {{{x0_cm, 0.0, 0.0}, radius_in_cm}, {{x0_cm + length_cm, 0.0, 0.0}, radius_out_cm}};
  return v;
}

inline Network single_vessel(double length_cm, double radius_in_cm, double radius_out_cm) {
  Network n;
  n.name = "single";
  n.length_unit = LengthUnit::kCentimetre;
  n.vessels = {make_vessel(0, std::nullopt, {}, length_cm, radius_in_cm, radius_out_cm)};
  return n;
}

// A 3-vessel portal-vein-like tree: a root and two daughters with Murray-like radii.
inline Network three_vessel_tree() {
  Network n;
  n.name = "three_vessel_tree";
  n.length_unit = LengthUnit::kCentimetre;
  n.vessels = {make_vessel(0, std::nullopt, {1, 2}, 4.0, 0.40, 0.38),
               make_vessel(1, 0, {}, 3.0, 0.32, 0.30, 4.0), make_vessel(2, 0, {}, 2.5, 0.27, 0.25, 4.0)};
  return n;
}

// Parameters with a sqrt_area wall of c0 = `c0_cm_per_s` for radius `r_cm` (f = 2ρc0²).
inline SolverParameters sqrt_area_parameters(double c0_cm_per_s, double r_cm, double period_s) {
  SolverParameters p;
  p.wall.law = WallLaw::kSqrtArea;
  const double f = 2.0 * p.blood.density_g_per_cm3 * c0_cm_per_s * c0_cm_per_s;  // (4/3)Eh/r0
  p.wall.thickness_cm = 0.1 * r_cm;
  p.wall.young_modulus_g_per_cm_s2 = 0.75 * f * r_cm / p.wall.thickness_cm;
  p.wall.p0_mmHg = 0.0;
  p.flow.period_s = period_s;
  return p;
}

// A synthetic liver-like tree (cm) grown by Murray's law r_parent³ = Σ r_daughter³: the widest terminal
// is split into two daughters carrying flow fractions 0.6 and 0.4 (r = r_out·w^{1/3}) until the tree has
// 1 + 2·n_splits vessels. Each vessel is `length_per_radius` radii long and tapers to `taper` of its
// inlet radius (default 0.95); the centerline
// runs in a plane, daughters at ±30° to the parent. Ids are breadth-first by construction.
inline Network murray_tree(const std::string& name, double root_radius_cm, int n_splits,
                           double length_per_radius = 10.0, double taper = 0.95) {
  Network n;
  n.name = name;
  n.length_unit = LengthUnit::kCentimetre;
  struct Geometry {
    double x, y, angle;
  };
  std::vector<Geometry> start;
  auto add = [&](std::optional<int> parent, double r_in, Geometry g) {
    const int id = static_cast<int>(n.vessels.size());
    const double length = length_per_radius * r_in;
    Vessel v = make_vessel(id, parent, {}, length, r_in, taper * r_in);
    v.points = {{{g.x, g.y, 0.0}, r_in},
                {{g.x + length * std::cos(g.angle), g.y + length * std::sin(g.angle), 0.0}, taper * r_in}};
    n.vessels.push_back(v);
    start.push_back(g);
    return id;
  };
  add(std::nullopt, root_radius_cm, {0.0, 0.0, 0.0});
  std::vector<int> queue = {0};  // terminals in breadth-first order
  for (int split = 0; split < n_splits; ++split) {
    // Split the first widest terminal in breadth-first order, so ids stay breadth-first.
    const auto widest = std::max_element(queue.begin(), queue.end(), [&](int a, int b) {
      return n.vessels[static_cast<std::size_t>(a)].radius_out <
             n.vessels[static_cast<std::size_t>(b)].radius_out;
    });
    const int parent = *widest;
    queue.erase(widest);
    const Vessel& p = n.vessels[static_cast<std::size_t>(parent)];
    const double r = p.radius_out;
    const Geometry g{p.points.back().position[0], p.points.back().position[1],
                     start[static_cast<std::size_t>(parent)].angle};
    const int a = add(parent, r * std::cbrt(0.6), {g.x, g.y, g.angle + 0.5});
    const int b = add(parent, r * std::cbrt(0.4), {g.x, g.y, g.angle - 0.5});
    n.vessels[static_cast<std::size_t>(parent)].children = {a, b};
    queue.push_back(a);
    queue.push_back(b);
  }
  return renumber_breadth_first(n, name);
}

}  // namespace hepaflow::solver::testing
