#include "solver/lax_wendroff.h"

#include <cmath>

namespace hepaflow::solver {
namespace {

// At one point: the convective flux q²/A, the friction, and the pressure p(A), for a wall law fixed at
// compile time so that the inner loops carry no branch on it.
template <WallLaw kLaw>
inline void point_terms(double a, double q, double f, double g, double p0, double friction_coefficient,
                        bool stokes, double& convective, double& friction, double& pressure) {
  const double s = std::sqrt(a);
  const double inv_s = 1.0 / s;  // one division for the three terms
  const double inv_a = inv_s * inv_s;
  convective = q * q * inv_a;
  friction = stokes ? -friction_coefficient * q * inv_s : -friction_coefficient * q * inv_a;
  // olufsen: p = p0 + f − G/√A (G = f·√A0); sqrt_area: p = p0 + G·√A − f (G = f/√A0).
  pressure = kLaw == WallLaw::kOlufsen ? p0 + f - g * inv_s : p0 + g * s - f;
}

// The predictor's area at j+1/2 of a tapered vessel. The mean of A_j and A_{j+1} exceeds the area at
// the midpoint's own r0 by about (Δ ln A)²/8 of it (A follows r0², exponential in x), and the wall law
// turns that into a pressure error of about f·(Δ ln A)²/16, which varies with f along the vessel: a
// 4 → 2.7 mm vein on 12 intervals had ten times its Poiseuille drop. The pressure, nearly uniform
// along the vessel, is averaged instead, moved by the step's area change `da` through dp/dA (olufsen:
// G/(2A√A) = (p0 + f − p)/(2A); sqrt_area: G/(2√A) = (p − p0 + f)/(2A)), and turned into the area at
// the midpoint's r0; `p_half` is that pressure. The mean area moved by `da` where the law has no area
// for it.
template <WallLaw kLaw>
inline double tapered_half_area(const VesselModel& v, int j, double a_mid, double da, double p_mean,
                                double& p_half) {
  const double f = v.fh[j];
  const double dpda = (kLaw == WallLaw::kOlufsen ? v.p0 + f - p_mean : p_mean - v.p0 + f) / (2.0 * a_mid);
  p_half = p_mean + dpda * da;
  const double a_half = law_area(kLaw, f, v.s0h[j], v.p0, p_half);
  if (a_half > 0.0) return a_half;
  p_half = law_pressure(kLaw, f, v.s0h[j], v.p0, a_mid + da);
  return a_mid + da;
}

template <WallLaw kLaw>
void step(VesselModel& v, double dt, double rho) {
  const int n = v.n_points;
  const double inv_rho = 1.0 / rho;
  const double r = dt / v.dx_cm;
  const double* a = v.area.data();
  const double* q = v.flow.data();
  double* convective = v.flux.data();
  double* friction = v.source.data();
  double* pressure = v.pressure_work.data();
  const bool stokes = v.stokes;
  const double kf = v.friction_coefficient;
  for (int j = 0; j < n; ++j) {
    point_terms<kLaw>(a[j], q[j], v.f[j], v.g[j], v.p0, kf, stokes, convective[j], friction[j], pressure[j]);
  }
  v.end_pressures = {pressure[0], pressure[1], pressure[n - 2], pressure[n - 1]};
  double* ah = v.area_half.data();
  double* qh = v.flow_half.data();
  const bool tapered = v.s0_log_step != 0.0;
  for (int j = 0; j + 1 < n; ++j) {
    const double a_mid = 0.5 * (a[j] + a[j + 1]);
    const double da = -0.5 * r * (q[j + 1] - q[j]);
    qh[j] = 0.5 * (q[j] + q[j + 1]) - 0.5 * r * (convective[j + 1] - convective[j]) -
            0.5 * r * inv_rho * a_mid * (pressure[j + 1] - pressure[j]) +
            0.25 * dt * (friction[j] + friction[j + 1]);
    if (tapered) {
      // pressure[j] is not read again: it becomes the half point's.
      ah[j] = tapered_half_area<kLaw>(v, j, a_mid, da, 0.5 * (pressure[j] + pressure[j + 1]), pressure[j]);
    } else {
      ah[j] = a_mid + da;
    }
  }
  // The half-step terms reuse the point arrays (the point values are no longer needed); a tapered
  // vessel's half-point pressures are already there.
  for (int j = 0; j + 1 < n; ++j) {
    double p_half = 0.0;
    point_terms<kLaw>(ah[j], qh[j], v.fh[j], v.gh[j], v.p0, kf, stokes, convective[j], friction[j], p_half);
    if (!tapered) pressure[j] = p_half;
  }
  double* an = v.area_next.data();
  double* qn = v.flow_next.data();
  for (int j = 1; j + 1 < n; ++j) {
    an[j] = a[j] - r * (qh[j] - qh[j - 1]);
    qn[j] = q[j] - r * (convective[j] - convective[j - 1]) -
            r * inv_rho * 0.5 * (ah[j] + ah[j - 1]) * (pressure[j] - pressure[j - 1]) +
            0.5 * dt * (friction[j] + friction[j - 1]);
  }
}

}  // namespace

void lax_wendroff_interior(VesselModel& vessel, double dt_s, double rho) {
  if (vessel.law == WallLaw::kOlufsen) {
    step<WallLaw::kOlufsen>(vessel, dt_s, rho);
  } else {
    step<WallLaw::kSqrtArea>(vessel, dt_s, rho);
  }
}

}  // namespace hepaflow::solver
