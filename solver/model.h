// The discretised network: per vessel a uniform grid with the tapered reference radius r0(x), the
// wall-law coefficients at grid and half-grid points, and the state (A, q). CGS units throughout
// (cm, g, s; pressure in dyn/cm^2, flow in cm^3/s = mL/s).
//
// Model (the paper's equations 1–2, conservative form, Olufsen et al. 2000 for the taper terms):
//   ∂A/∂t + ∂q/∂x = 0
//   ∂q/∂t + ∂(q²/A + B(A, x))/∂x = F(A, q) + T(A, x)
// where B is a flux with ∂B/∂A = (A/ρ)·∂p/∂A and T = ∂B/∂x|_A − (A/ρ)·∂p/∂x|_A collects the terms
// a tapering r0(x) adds. With f = (4/3)·Eh/r0 and s0 = sqrt(A0) = sqrt(π)·r0:
//   olufsen:   p = p0 + f(1 − s0/sqrt(A)),  B = G·sqrt(A)/ρ,       G = f·s0,
//              T = (2·sqrt(A)·dG/dx − A·df/dx)/ρ
//   sqrt_area: p = p0 + f(sqrt(A)/s0 − 1),  B = G·A^{3/2}/(3ρ),    G = f/s0  (= β of the benchmarks),
//              T = (A·df/dx − (2/3)·A^{3/2}·dG/dx)/ρ
// The wave speed is c² = (A/ρ)∂p/∂A (olufsen: G/(2ρ·sqrt(A)); sqrt_area: G·sqrt(A)/(2ρ)), so that at
// A0 both give c0 = sqrt(f/(2ρ)) = sqrt((2/3)·Eh/(ρ·r0)). The Riemann invariants are u ± Φ(A) with
// Φ' = c/A: Φ = −4c (olufsen) and Φ = +4c (sqrt_area).
// Friction F: Stokes layer (paper) −(2πνR/δ)·q/A with R = sqrt(A/π), δ = sqrt(νT/2π); power-law
// profile −K_R·q/A, K_R = 2π(γ+2)ν (γ = 2: Poiseuille, 8πν).
#pragma once

#include <array>
#include <cmath>
#include <memory>
#include <vector>

#include "pipeline/error.h"
#include "solver/outlet_convolution.h"
#include "solver/parameters.h"

namespace hepaflow::solver {

inline double law_pressure(WallLaw law, double f, double s0, double p0, double area) {
  const double s = std::sqrt(area);
  return law == WallLaw::kOlufsen ? p0 + f * (1.0 - s0 / s) : p0 + f * (s / s0 - 1.0);
}

// The area at pressure p, or a non-positive value when the law has no area for it (olufsen:
// p − p0 ≥ f; sqrt_area: p − p0 ≤ −f).
inline double law_area(WallLaw law, double f, double s0, double p0, double pressure) {
  const double ratio = (pressure - p0) / f;
  const double s = law == WallLaw::kOlufsen ? (ratio < 1.0 ? s0 / (1.0 - ratio) : -1.0) : s0 * (1.0 + ratio);
  return s > 0.0 ? s * s : -1.0;
}

// G as defined above from f and s0.
inline double law_g(WallLaw law, double f, double s0) { return law == WallLaw::kOlufsen ? f * s0 : f / s0; }

inline double law_wave_speed(WallLaw law, double g, double rho, double area) {
  const double s = std::sqrt(area);
  return law == WallLaw::kOlufsen ? std::sqrt(g / (2.0 * rho * s)) : std::sqrt(g * s / (2.0 * rho));
}

// c² (the CFL guard compares squares: one square root fewer).
inline double squared_wave_speed(WallLaw law, double g, double rho, double area) {
  const double s = std::sqrt(area);
  return law == WallLaw::kOlufsen ? g / (2.0 * rho * s) : g * s / (2.0 * rho);
}

// Φ(A) of the Riemann invariants u ± Φ(A).
// Φ from the wave speed c at the same area, for callers that have c already.
inline double law_phi_of_speed(WallLaw law, double c) {
  return law == WallLaw::kOlufsen ? -4.0 * c : 4.0 * c;
}

inline double law_phi(WallLaw law, double g, double rho, double area) {
  return law_phi_of_speed(law, law_wave_speed(law, g, rho, area));
}

enum class OutletEnd { kInlet, kOutlet };

// Thrown inside a run when a point's characteristic speed exceeds Δx/Δt; simulate() catches it and
// restarts with a Δt small enough for the speed met (solver/simulation.h), so it never leaves the
// solver.
// The run did not become periodic within numerics.max_periods: an input problem (an Error), but not
// a blow-up, so simulate() does not run it again on the uniform grid.
struct NotPeriodic : Error {
  using Error::Error;
};

struct CflViolation {
  int vessel_id = 0;
  double t_s = 0.0;
  double speed_cm_per_s = 0.0;  // |u| + c met
  double limit_cm_per_s = 0.0;  // Δx/Δt
};

struct VesselModel {
  int id = 0;
  WallLaw law = WallLaw::kOlufsen;
  double length_cm = 0.0;
  double dx_cm = 0.0;
  int n_points = 0;  // odd, so that the midpoint is a grid point
  double p0 = 0.0;   // dyn/cm^2
  // Friction: F = −friction_coefficient·q/sqrt(A) (Stokes) or −friction_coefficient·q/A (power law).
  double friction_coefficient = 0.0;
  bool stokes = true;

  // At grid points j = 0..n−1 and half points j+1/2, j = 0..n−2.
  std::vector<double> r0, f, s0, g, dgdx, dfdx;
  std::vector<double> fh, s0h, gh, dgdxh, dfdxh;
  // ln(s0_{j+1}/s0_j), the same for every interval of the exponential taper (0: a uniform vessel).
  double s0_log_step = 0.0;
  // p at points 0, 1, n−2 and n−1 of the current level, recorded by the interior step
  // (lax_wendroff_interior) for the boundary points of the same step.
  std::array<double, 4> end_pressures{};

  // State at time level n, and the next level being computed.
  std::vector<double> area, flow, area_next, flow_next;
  // Work arrays of the Lax–Wendroff step (no allocation per step).
  std::vector<double> flux, source, pressure_work, area_half, flow_half;

  double pressure(int j, double a) const { return law_pressure(law, f[j], s0[j], p0, a); }
  double wave_speed(int j, double a, double rho) const { return law_wave_speed(law, g[j], rho, a); }
  double phi(int j, double a, double rho) const { return law_phi(law, g[j], rho, a); }
  double friction(double a, double q) const {
    return stokes ? -friction_coefficient * q / std::sqrt(a) : -friction_coefficient * q / a;
  }
};

}  // namespace hepaflow::solver
