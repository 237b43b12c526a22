#include "solver/junction.h"

#include <array>
#include <cmath>
#include <limits>
#include <string>

#include "pipeline/error.h"
#include "solver/boundary.h"

namespace hepaflow::solver {

Junction::Junction(VesselModel* parent, const std::vector<VesselModel*>& daughters) {
  Branch to_parent;
  to_parent.vessel = parent;
  to_parent.point_idx = parent->n_points - 1;
  to_parent.sign = 1.0;
  branches_.push_back(to_parent);
  for (VesselModel* d : daughters) {
    Branch to_daughter;
    to_daughter.vessel = d;
    to_daughter.point_idx = 0;
    to_daughter.sign = -1.0;
    branches_.push_back(to_daughter);
  }
}

bool Junction::branch_area(Branch& b, double pressure, double rho, JunctionPressure continuity) const {
  const VesselModel& v = *b.vessel;
  const int j = b.point_idx;
  const double static_area = law_area(v.law, v.f[j], v.s0[j], v.p0, pressure);
  if (static_area <= 0.0) return false;
  if (continuity == JunctionPressure::kStatic) {
    b.area = static_area;
    return true;
  }
  // Total pressure: p(A) + ρu²/2 = P with u = W − sign·Φ(A); h' = (ρc/A)(c − sign·u) > 0.
  double a = b.area > 0.0 ? b.area : static_area;
  for (int it = 0; it < 40; ++it) {
    const double c = v.wave_speed(j, a, rho);
    const double u = b.invariant - b.sign * v.phi(j, a, rho);
    const double h = v.pressure(j, a) + 0.5 * rho * u * u - pressure;
    const double slope = rho * c / a * (c - b.sign * u);
    double step = h / slope;
    while (a - step <= 0.0) step *= 0.5;
    a -= step;
    if (std::abs(step) <= 1e-14 * a) break;
  }
  b.area = a;
  return std::isfinite(a) && a > 0.0;
}

std::array<double, 2> Junction::pressure_guess() const {
  constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
  return {has_pressure_ ? pressure_ : kNone, has_previous_ ? previous_pressure_ : kNone};
}

void Junction::set_pressure_guess(const std::array<double, 2>& pressures) {
  has_pressure_ = std::isfinite(pressures[0]);
  pressure_ = has_pressure_ ? pressures[0] : 0.0;
  has_previous_ = has_pressure_ && std::isfinite(pressures[1]);
  previous_pressure_ = has_previous_ ? pressures[1] : 0.0;
}

void Junction::accept(double pressure) {
  previous_pressure_ = pressure_;
  has_previous_ = true;
  pressure_ = pressure;
  for (const Branch& b : branches_) {
    b.vessel->area_next[b.point_idx] = b.area;
    b.vessel->flow_next[b.point_idx] = b.flow;
  }
}

void Junction::solve(double dt, double rho, JunctionPressure continuity, double tolerance, int max_iterations,
                     double t_s) {
  for (Branch& b : branches_) {
    b.invariant =
        outgoing_invariant(*b.vessel, b.sign > 0 ? OutletEnd::kOutlet : OutletEnd::kInlet, dt, rho, t_s);
    b.area = b.vessel->area[b.point_idx];
  }
  if (!has_pressure_) {
    const Branch& p = branches_.front();
    pressure_ = p.vessel->pressure(p.point_idx, p.area);
    has_pressure_ = true;
  }
  // The pressure extrapolated from the last two steps: off by O(Δt²), so that the linear step below
  // usually finishes at once.
  double pressure = has_previous_ ? 2.0 * pressure_ - previous_pressure_ : pressure_;
  // g(P) = Σ sign·q(P); dq/dA = u − sign·c; dA/dP = A/(ρc²) (static) or 1/h' (total).
  auto evaluate = [&](double p, double& g, double& slope, double& scale) {
    g = 0.0;
    slope = 0.0;
    scale = 1.0;  // 1 mL/s: the flow scale below which imbalances are absolute
    for (Branch& b : branches_) {
      if (!branch_area(b, p, rho, continuity)) return false;
      const VesselModel& v = *b.vessel;
      const double a = b.area;
      const double c = v.wave_speed(b.point_idx, a, rho);
      const double u = b.invariant - b.sign * law_phi_of_speed(v.law, c);
      const double q = a * u;
      const double dqda = u - b.sign * c;
      const double dadp =
          continuity == JunctionPressure::kStatic ? a / (rho * c * c) : a / (rho * c * (c - b.sign * u));
      b.area_per_pressure = dadp;
      b.flow = q;
      b.flow_per_pressure = dqda * dadp;
      g += b.sign * q;
      slope += b.sign * dqda * dadp;
      scale += std::abs(q);
    }
    return std::isfinite(g) && std::isfinite(slope);
  };
  double g = 0.0, slope = 0.0, scale = 1.0;
  bool ok = evaluate(pressure, g, slope, scale);
  for (int it = 0; it < max_iterations && ok; ++it) {
    if (std::abs(g) < tolerance * scale) {
      last_iterations_ = it;
      accept(pressure);
      return;
    }
    if (!(slope < 0.0)) break;  // not subcritical: Newton has no descent direction
    double step = g / slope;
    // Near the root one Newton step leaves an imbalance of O(g²): below sqrt(tolerance), the step's
    // linearisation (areas and flows moved along their slopes) is as good as another iteration and
    // balances the flows exactly, the invariants and the common pressure to O(g²).
    if (std::abs(g) < std::sqrt(tolerance) * scale) {
      for (Branch& b : branches_) {
        b.area -= b.area_per_pressure * step;
        b.flow -= b.flow_per_pressure * step;
      }
      last_iterations_ = it + 1;
      accept(pressure - step);
      return;
    }
    // Halve a step that leaves the laws' domain (an area that does not exist).
    for (int halving = 0; halving < 30; ++halving) {
      const double trial = pressure - step;
      double g_trial = 0.0, slope_trial = 0.0, scale_trial = 1.0;
      if (evaluate(trial, g_trial, slope_trial, scale_trial)) {
        pressure = trial;
        g = g_trial;
        slope = slope_trial;
        scale = scale_trial;
        break;
      }
      step *= 0.5;
      ok = halving < 29;
    }
  }
  throw Error("", "junction at the outlet of vessel " + std::to_string(parent_id()),
              "Newton did not converge (flow imbalance " + std::to_string(g) +
                  " mL/s) at t = " + std::to_string(t_s) + " s");
}

void Junction::balance_volumes() {
  // The common pressure moves by ΔP, each end's area with it by (dA/dP)·ΔP from the area that solve()
  // matched, and ΔP is the one that gives back the half cells' total volume Σ (Δx/2)·A. The volume is
  // exact, being linear in ΔP; pressures then agree to O(ΔP²), round-off beside the O(Δx²) jump that
  // the cells' own balances had left.
  double volume_missing = 0.0, volume_per_pressure = 0.0;
  for (const Branch& b : branches_) {
    const double half_cell = 0.5 * b.vessel->dx_cm;
    volume_missing += half_cell * (b.vessel->area_next[b.point_idx] - b.area);
    volume_per_pressure += half_cell * b.area_per_pressure;
  }
  const double pressure_change = volume_missing / volume_per_pressure;
  for (const Branch& b : branches_)
    b.vessel->area_next[b.point_idx] = b.area + b.area_per_pressure * pressure_change;
}

}  // namespace hepaflow::solver
