#include "solver/boundary.h"

#include <cmath>
#include <limits>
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

// The outgoing invariant of a tapered vessel, from the characteristic relation in pressure and
// velocity: along dx/dt = u ± c,
//   du ± dp/(ρc) = [F/A ∓ u·c·∂(ln A)/∂x|_p] dt,
// with ∫dp/(ρc) at the end's coefficients, which is Φ there (solver/model.h). The form in A instead,
// dW/dt = F/A − (1/ρ)·∂p/∂x|_A ± λ·∂Φ/∂x|_A, holds two taper terms of order c²/r0·dr0/dx that cancel
// to the flow's small pressure gradient, and the foot's area, interpolated linearly where A follows a
// tapering r0(x), is off by O((ΔA/A)²) in a W a hundred times u: a 4 → 2.7 mm vein on 12 intervals had
// its outlet pressure 2 % below R·q. Here the pressure, nearly uniform along a vessel, is interpolated;
// at rest with a uniform pressure the relation holds exactly; and its taper term is of order u.
double tapered_invariant(const VesselModel& v, int j, int k, double xi, double sign, double dt, double rho) {
  // p_j and p_k as the interior step of this level computed them.
  const double pj = v.end_pressures[k > j ? 0 : 3];
  const double pk = v.end_pressures[k > j ? 1 : 2];
  const double pf = pj + xi * (pk - pj);
  const double qf = v.flow[j] + xi * (v.flow[k] - v.flow[j]);
  // The foot's own area: s0 exactly (exponential in x; |y| ≤ max_taper_per_interval, so four terms of
  // the series are exact to y⁵/120), f linearly (A depends on it only through (p − p0)/f, small).
  const double y = (k > j ? xi : -xi) * v.s0_log_step;
  const double s0f = v.s0[j] * (1.0 + y * (1.0 + y * (0.5 + y * (1.0 / 6.0 + y * (1.0 / 24.0)))));
  const double ff = v.f[j] + xi * (v.f[k] - v.f[j]);
  const double af = law_area(v.law, ff, s0f, v.p0, pf);
  const double a_end = law_area(v.law, v.f[j], v.s0[j], v.p0, pf);  // p_f at the end's coefficients
  if (!(af > 0.0 && a_end > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  const double inv_sf = 1.0 / std::sqrt(af);
  const double uf = qf * inv_sf * inv_sf;
  const double friction_per_area =
      -v.friction_coefficient * qf * inv_sf * inv_sf * (v.stokes ? inv_sf : inv_sf * inv_sf);
  // ∂(ln A)/∂x at fixed p: olufsen A = s0²·(f/(f − Δp))², sqrt_area A = s0²·(1 + Δp/f)², Δp = p − p0.
  const double dp = pf - v.p0, f = v.f[j];
  const double dlna_dx =
      2.0 * v.s0_log_step / v.dx_cm - (v.law == WallLaw::kOlufsen ? 2.0 * v.dfdx[j] * dp / (f * (f - dp))
                                                                  : 2.0 * v.dfdx[j] * dp / (f * (f + dp)));
  // c at the end's coefficients serves the taper term too (it is of order u there).
  const double c_end = v.wave_speed(j, a_end, rho);
  return uf + sign * law_phi_of_speed(v.law, c_end) + dt * (friction_per_area - sign * uf * c_end * dlna_dx);
}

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
  const double sign = end == OutletEnd::kOutlet ? 1.0 : -1.0;
  if (v.s0_log_step != 0.0 || v.dfdx[j] != 0.0) {
    const double w = tapered_invariant(v, j, k, xi, sign, dt, rho);
    if (!std::isfinite(w)) fail(v, t_s, "the pressure at the characteristic's foot has no area");
    return w;
  }
  const double af = a + xi * (v.area[k] - a);
  const double qf = q + xi * (v.flow[k] - q);
  // A uniform vessel: along the characteristic dW/dt = F/A, the friction integrated with one Euler step.
  return qf / af + sign * v.phi(j, af, rho) + dt * v.friction(af, qf) / af;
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
