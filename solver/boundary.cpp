#include "solver/boundary.h"

#include <cmath>
#include <string>

#include "pipeline/error.h"

namespace hepaflow::solver {
namespace {

[[noreturn]] void fail(const VesselModel& vessel, double t_s, const std::string& problem) {
  throw Error("", "vessel " + std::to_string(vessel.id), problem + " at t = " + std::to_string(t_s) + " s");
}

// Newton iterations for the scalar boundary equations: they are monotone in A for subcritical flow,
// so a few steps from the previous area reach round-off.
constexpr int kMaxBoundaryIterations = 40;
constexpr double kBoundaryTolerance = 1e-13;
// The last Newton step of an equation whose next step would be below kBoundaryTolerance.
constexpr double kLinearStep = 3e-7;

}  // namespace

double outgoing_invariant(const VesselModel& v, OutletEnd end, double dt, double rho, double t_s) {
  const int n = v.n_points;
  const int j = end == OutletEnd::kOutlet ? n - 1 : 0;
  const int k = end == OutletEnd::kOutlet ? n - 2 : 1;  // the neighbour towards the interior
  const double a = v.area[j];
  const double q = v.flow[j];
  const double u = q / a;
  const double c = v.wave_speed(j, a, rho);
  if (!(std::abs(u) < c))
    fail(v, t_s,
         "flow is not subcritical (|u| >= c) at its " +
             std::string(end == OutletEnd::kOutlet ? "outlet" : "inlet"));
  const double lambda = end == OutletEnd::kOutlet ? u + c : -(u - c);  // speed towards the end, > 0
  const double xi = lambda * dt / v.dx_cm;
  if (!(xi <= 1.0)) throw CflViolation{v.id, t_s, lambda, v.dx_cm / dt};
  const double af = a + xi * (v.area[k] - a);
  const double qf = q + xi * (v.flow[k] - q);
  const double sign = end == OutletEnd::kOutlet ? 1.0 : -1.0;
  // Along the characteristic dW/dt = F/A − (1/ρ)·∂p/∂x|_A ± λ·∂Φ/∂x|_A. Evaluating Φ at the foot with
  // the end's coefficients accounts for the last term; the taper's ∂p/∂x|_A (olufsen: f' − G'/sqrt(A);
  // sqrt_area: G'·sqrt(A) − f') and the friction are integrated with one Euler step.
  const double s = std::sqrt(af);
  const double dpdx = v.law == WallLaw::kOlufsen ? v.dfdx[j] - v.dgdx[j] / s : v.dgdx[j] * s - v.dfdx[j];
  return qf / af + sign * v.phi(j, af, rho) + dt * (v.friction(af, qf) / af - dpdx / rho);
}

void apply_inflow(VesselModel& v, double q, double w2, double rho, double t_s) {
  // q/A − Φ(A) = W2; the residual decreases strictly in A for subcritical flow.
  double a = v.area[0];
  for (int it = 0; it < kMaxBoundaryIterations; ++it) {
    const double c = v.wave_speed(0, a, rho);
    const double residual = q / a - v.phi(0, a, rho) - w2;
    const double slope = -q / (a * a) - c / a;
    double step = residual / slope;
    while (a - step <= 0.0) step *= 0.5;
    a -= step;
    if (std::abs(step) <= kBoundaryTolerance * a) {
      v.area_next[0] = a;
      v.flow_next[0] = q;
      return;
    }
  }
  fail(v, t_s, "the inflow condition did not converge");
}

double apply_affine_outlet(VesselModel& v, double pa, double pb, double w1, double rho, double t_s) {
  // p(A) − a − b·q(A) = 0 with q = A·(W1 − Φ(A)); increasing in A for subcritical flow and b ≥ 0.
  const int j = v.n_points - 1;
  double a = v.area[j];
  for (int it = 0; it < kMaxBoundaryIterations; ++it) {
    const double c = v.wave_speed(j, a, rho);
    const double u = w1 - law_phi_of_speed(v.law, c);
    const double residual = v.pressure(j, a) - pa - pb * a * u;
    const double slope = rho * c * c / a - pb * (u - c);
    double step = residual / slope;
    while (a - step <= 0.0) step *= 0.5;
    // Newton converges quadratically: after a step below kLinearStep·A the next would be below
    // kBoundaryTolerance·A, so the flow is taken along its slope dq/dA = u − c instead.
    if (std::abs(step) <= kLinearStep * a) {
      const double q = a * u - (u - c) * step;
      v.area_next[j] = a - step;
      v.flow_next[j] = q;
      return q;
    }
    a -= step;
  }
  fail(v, t_s, "the outlet condition did not converge");
}

void conserve_end_volumes(VesselModel& v, double dt) {
  const int n = v.n_points;
  const double r = 2.0 * dt / v.dx_cm;
  const double inlet_flow = 0.5 * (v.flow[0] + v.flow_next[0]);
  const double outlet_flow = 0.5 * (v.flow[n - 1] + v.flow_next[n - 1]);
  v.area_next[0] = v.area[0] - r * (v.flow_half[0] - inlet_flow);
  v.area_next[n - 1] = v.area[n - 1] - r * (outlet_flow - v.flow_half[n - 2]);
}

}  // namespace hepaflow::solver
