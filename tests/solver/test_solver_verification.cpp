// Verification of the time-domain solver against closed forms and invariants: steady Poiseuille flow
// in a compliant tube, the linear wave speed, the observed order of convergence, mass conservation at
// junctions and over the cycle, the RCR benchmark identity, and Newton at a trifurcation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>

#include "pipeline/progress.h"
#include "solver/model.h"
#include "solver/simulation.h"
#include "tests/solver/solver_test_util.h"

namespace hepaflow::solver {
namespace {

using testing::make_vessel;
using testing::single_vessel;
using testing::sqrt_area_parameters;

class SolverVerification : public ::testing::Test {
 protected:
  void SetUp() override { Progress::set_quiet(true); }
};

double mean_of(const std::vector<double>& v) {
  return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

// Steady flow Q through a uniform compliant tube: the exact steady equations reduce to
// dA/dx = −(K_R·Q/A)/(c² − u²) (mass: Q constant; momentum with the convective term), integrated here
// with RK4 from the outlet state p(A_L) = p_v + R·Q to the inlet. Without compliance and convection
// this is Poiseuille's Δp = 8μLQ/(πr⁴).
double steady_pressure_drop(const SolverParameters& p, double length_cm, double r_cm, double q,
                            double p_out) {
  const double rho = p.blood.density_g_per_cm3;
  const double f = p.wall.stiffness(r_cm);
  const double s0 = std::sqrt(std::numbers::pi) * r_cm;
  const double g = law_g(p.wall.law, f, s0);
  const double p0 = p.wall.p0_mmHg * kDynPerCm2PerMmHg;
  const double k = 2.0 * std::numbers::pi * (p.flow.gamma + 2.0) * p.blood.viscosity_g_per_cm_s / rho;
  auto slope = [&](double a) {
    const double c = law_wave_speed(p.wall.law, g, rho, a);
    const double u = q / a;
    return -(k * q / a) / (c * c - u * u);
  };
  double a = law_area(p.wall.law, f, s0, p0, p_out);
  const int n_steps = 2000;
  const double h = -length_cm / n_steps;  // from x = L back to x = 0
  for (int i = 0; i < n_steps; ++i) {
    const double k1 = slope(a);
    const double k2 = slope(a + 0.5 * h * k1);
    const double k3 = slope(a + 0.5 * h * k2);
    const double k4 = slope(a + h * k3);
    a += h * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0;
  }
  return law_pressure(p.wall.law, f, s0, p0, a) - p_out;
}

TEST_F(SolverVerification, SteadyPoiseuillePressureDropInCompliantTube) {
  const double length_cm = 10.0, r_cm = 0.2, q = 2.0;  // mL/s; Re ≈ 200, laminar
  SolverParameters p = sqrt_area_parameters(400.0, r_cm, 1.0);
  p.flow.profile = VelocityProfile::kPowerLaw;
  p.flow.gamma = 2.0;  // Poiseuille, K_R = 8πν
  p.outlet.kind = OutletKind::kResistance;
  p.outlet.resistance_dyn_s_per_cm5 = 10000.0;  // p ≈ 20000 dyn/cm², A up ~12%
  p.numerics.grid = GridSpacing::kPointsPerCm;
  p.numerics.points_per_cm = 10.0;
  p.numerics.periodicity_tolerance = 1e-8;
  p.numerics.max_periods = 40;
  const SimulationResult r =
      simulate(single_vessel(length_cm, r_cm, r_cm), p, InflowWaveform::constant(q, 1.0));
  const PointSeries& prox = r.vessels[0].series[0];
  const PointSeries& dist = r.vessels[0].series[2];
  const double dp = prox.p.back() - dist.p.back();
  const double expected = steady_pressure_drop(p, length_cm, r_cm, q, p.outlet.resistance_dyn_s_per_cm5 * q);
  const double poiseuille =
      8.0 * p.blood.viscosity_g_per_cm_s * length_cm * q / (std::numbers::pi * std::pow(r_cm, 4));
  // The compliance correction is a few percent here, so the comparison below discriminates it.
  EXPECT_GT(std::abs(expected - poiseuille) / poiseuille, 0.005);
  // Lax–Wendroff is second order: at 10 points/cm the steady profile (curvature of A(x) ~ 1e-3/cm²)
  // is reproduced to ~1e-4 relative; 0.2% also covers the residual transient (tolerance 1e-8 of 1 mmHg).
  EXPECT_NEAR(dp, expected, 2e-3 * expected) << "Poiseuille without compliance: " << poiseuille;
  EXPECT_NEAR(dist.q.back(), q, 1e-6 * q);
}

// Peak time of a sampled series by a parabola through the largest sample and its neighbours.
double peak_time(const std::vector<double>& v, double dt) {
  const auto it = std::max_element(v.begin() + 1, v.end() - 1);
  const auto m = static_cast<std::size_t>(it - v.begin());
  const double y0 = v[m - 1], y1 = v[m], y2 = v[m + 1];
  const double offset = 0.5 * (y0 - y2) / (y0 - 2.0 * y1 + y2);
  return (static_cast<double>(m) + offset) * dt;
}

// A smooth pulse q = q1·sin²(πt/τ) for t < τ, then 0, sampled finely (piecewise-linear input).
InflowWaveform pulse_inflow(double q1, double tau_s, double period_s) {
  std::vector<double> t, q;
  const int n = 20000;
  for (int i = 0; i <= n; ++i) {
    const double ti = period_s * i / n;
    t.push_back(ti);
    const double s = ti < tau_s ? std::sin(std::numbers::pi * ti / tau_s) : 0.0;
    q.push_back(q1 * s * s);
  }
  return InflowWaveform(t, q, period_s);
}

TEST_F(SolverVerification, LinearWaveSpeedFromPulseArrival) {
  // A small pulse (u/c ~ 3e-3, so the wave is linear) in a long uniform tube with a matched resistance
  // outlet (R = ρc0/A0, no reflection); nearly inviscid so that the pulse keeps its shape.
  const double length_cm = 40.0, r_cm = 0.5, c0 = 500.0;
  for (WallLaw law : {WallLaw::kSqrtArea, WallLaw::kOlufsen}) {
    SolverParameters p = sqrt_area_parameters(c0, r_cm, 0.2);
    if (law == WallLaw::kOlufsen) {
      // Eh/r0 = k3 with k1 = 0, so that c0 = sqrt((2/3)·Eh/r0/ρ) = 500 cm/s.
      p.wall.law = WallLaw::kOlufsen;
      p.wall.k1_g_per_cm_s2 = 0.0;
      p.wall.k3_g_per_cm_s2 = 1.5 * p.blood.density_g_per_cm3 * c0 * c0;
    }
    p.blood.viscosity_g_per_cm_s = 1e-6;
    p.flow.profile = VelocityProfile::kPowerLaw;
    p.flow.gamma = 2.0;
    const double a0 = std::numbers::pi * r_cm * r_cm;
    p.outlet.kind = OutletKind::kResistance;
    p.outlet.resistance_dyn_s_per_cm5 = p.blood.density_g_per_cm3 * c0 / a0;
    p.numerics.grid = GridSpacing::kPointsPerCm;
    p.numerics.points_per_cm = 20.0;
    SimulationOptions options;
    options.initial_state = InitialState::kRest;
    options.fixed_periods = 1;
    options.max_samples_per_period = 1 << 20;  // every step, for the peak times
    const SimulationResult r =
        simulate(single_vessel(length_cm, r_cm, r_cm), p, pulse_inflow(0.2, 0.02, 0.2), options);
    const double travel = peak_time(r.vessels[0].series[2].q, r.sample_dt_s) -
                          peak_time(r.vessels[0].series[0].q, r.sample_dt_s);
    // The pulse spans ~200 grid points, so the scheme's phase error is ~1e-4; the nonlinear speed-up
    // (u ± c − c0)/c0 is ~6e-4 at the peak (u/c0 = 5e-4); the peak time is resolved to ~1e-4 of the
    // travel time by the parabola; 0.2% covers them.
    EXPECT_NEAR(travel, length_cm / c0, 2e-3 * length_cm / c0) << "law " << static_cast<int>(law);
    std::printf("wave speed (%s law): travel %.6f s, L/c0 %.6f s\n",
                law == WallLaw::kOlufsen ? "olufsen" : "sqrt_area", travel, length_cm / c0);
  }
}

TEST_F(SolverVerification, SecondOrderConvergenceOnSmoothProblem) {
  // A tapered vessel with the paper's stiffness law and Stokes friction, a smooth inflow from rest and
  // a reflecting resistance outlet; midpoint flow and pressure over one period at 2, 4 and 8 points/cm
  // against 32 points/cm, with Δt halved along with Δx (fixed Courant number).
  SolverParameters p;
  p.wall.law = WallLaw::kOlufsen;
  p.wall.k1_g_per_cm_s2 = 2e6;
  p.wall.k2_per_cm = -25.0;
  p.wall.k3_g_per_cm_s2 = 3e5;
  p.wall.p0_mmHg = 0.0;
  p.flow.period_s = 0.5;
  p.outlet.kind = OutletKind::kResistance;
  p.outlet.resistance_dyn_s_per_cm5 = 2.0 * 1.057 * 440.0 / (std::numbers::pi * 0.04);
  std::vector<double> t, q;
  for (int i = 0; i <= 40000; ++i) {
    const double ti = 0.5 * i / 40000.0;
    t.push_back(ti);
    q.push_back(3.0 * std::pow(std::sin(std::numbers::pi * ti / 0.5), 2));
  }
  const InflowWaveform inflow(t, q, 0.5);
  const Network network = single_vessel(10.0, 0.3, 0.2);
  auto run = [&](double points_per_cm, int n_steps) {
    SolverParameters pp = p;
    pp.numerics.grid = GridSpacing::kPointsPerCm;
    pp.numerics.points_per_cm = points_per_cm;
    SimulationOptions options;
    options.initial_state = InitialState::kRest;
    options.fixed_periods = 1;
    options.n_steps_per_period = n_steps;
    options.record_point_means = false;
    options.max_samples_per_period = 1 << 20;  // every step, to compare levels at equal times
    return simulate(network, pp, inflow, options);
  };
  const int n0 = 1000;
  const SimulationResult reference = run(32.0, 16 * n0);
  std::vector<double> q_error, p_error;
  for (int level = 0; level < 3; ++level) {
    const int factor = 1 << level;
    const SimulationResult r = run(2.0 * factor, n0 * factor);
    const int stride = 16 / factor;
    double eq = 0.0, ep = 0.0;
    for (std::size_t m = 0; m < r.vessels[0].series[1].q.size(); ++m) {
      const std::size_t mr = m * static_cast<std::size_t>(stride);
      eq = std::max(eq, std::abs(r.vessels[0].series[1].q[m] - reference.vessels[0].series[1].q[mr]));
      ep = std::max(ep, std::abs(r.vessels[0].series[1].p[m] - reference.vessels[0].series[1].p[mr]));
    }
    q_error.push_back(eq);
    p_error.push_back(ep);
  }
  for (int level = 0; level < 2; ++level) {
    const double order_q = std::log2(q_error[level] / q_error[level + 1]);
    const double order_p = std::log2(p_error[level] / p_error[level + 1]);
    std::printf(
        "convergence: h/%d -> h/%d: q error %.3e -> %.3e (order %.2f), p error %.3e -> %.3e (order %.2f)\n",
        1 << level, 2 << level, q_error[level], q_error[level + 1], order_q, p_error[level],
        p_error[level + 1], order_p);
    // Two-step Lax–Wendroff is second order; against a reference 4× finer than the finest level the
    // reference's own error lowers the observed order by < 0.1, hence 1.8.
    EXPECT_GT(order_q, 1.8);
    EXPECT_GT(order_p, 1.8);
  }
}

// A parent with `n_daughters` daughters of different sizes and RCR outlets, sqrt_area walls.
Network junction_network(int n_daughters) {
  Network n;
  n.name = "junction";
  n.length_unit = LengthUnit::kCentimetre;
  std::vector<int> children;
  for (int i = 1; i <= n_daughters; ++i) children.push_back(i);
  n.vessels.push_back(make_vessel(0, std::nullopt, children, 5.0, 0.5, 0.45));
  for (int i = 1; i <= n_daughters; ++i) {
    const double r = 0.38 - 0.05 * (i - 1);
    n.vessels.push_back(make_vessel(i, 0, {}, 3.0 + i, r, 0.9 * r, 5.0));
  }
  return n;
}

SolverParameters junction_parameters() {
  SolverParameters p = sqrt_area_parameters(500.0, 0.4, 0.8);
  p.wall.p0_mmHg = 80.0;
  p.flow.profile = VelocityProfile::kPowerLaw;
  p.flow.gamma = 9.0;
  p.outlet.kind = OutletKind::kRcr;
  p.outlet.r1_dyn_s_per_cm5 = 2000.0;
  p.outlet.r2_dyn_s_per_cm5 = 20000.0;
  p.outlet.c_cm5_per_dyn = 2e-5;
  p.numerics.periodicity_tolerance = 1e-4;
  p.numerics.max_periods = 80;
  // The junction tests below hold the end areas' first-order (O(Δx)) truncation to what it is at 10
  // points per cm; on the default wavelength grid (Δx ≈ 1 cm here) it is 2e-3 of the pulse pressure.
  p.numerics.grid = GridSpacing::kPointsPerCm;
  p.numerics.points_per_cm = 10.0;
  return p;
}

InflowWaveform harmonic_inflow(double period_s) {
  std::vector<double> t, q;
  for (int i = 0; i <= 400; ++i) {
    const double w = 2.0 * std::numbers::pi * i / 400.0;
    t.push_back(period_s * i / 400.0);
    q.push_back(8.0 + 6.0 * std::sin(w) + 2.0 * std::sin(2.0 * w));
  }
  return InflowWaveform(t, q, period_s);
}

TEST_F(SolverVerification, MassConservationAtJunctionAndOverTheCycle) {
  const Network network = junction_network(2);
  const SolverParameters p = junction_parameters();
  const InflowWaveform inflow = harmonic_inflow(0.8);
  const SimulationResult r = simulate(network, p, inflow);
  const PointSeries& parent = r.vessels[0].series[2];
  const auto [p_lo, p_hi] = std::minmax_element(parent.p.begin(), parent.p.end());
  const double pulse = *p_hi - *p_lo;
  double worst_jump = 0.0;
  for (std::size_t m = 0; m < parent.q.size(); ++m) {
    double out = 0.0, scale = 1.0 + std::abs(parent.q[m]);
    for (int d = 1; d <= 2; ++d) {
      out += r.vessels[d].series[0].q[m];
      scale += std::abs(r.vessels[d].series[0].q[m]);
      worst_jump = std::max(worst_jump, std::abs(r.vessels[d].series[0].p[m] - parent.p[m]));
    }
    // The junction Newton tolerance is 1e-10 of the flow scale.
    ASSERT_NEAR(parent.q[m], out, 1e-9 * scale) << "step " << m;
  }
  // The junction solves static pressure continuity with the characteristics; the end areas then
  // follow the half-cell volume balance (solver/boundary.h), which differs from the characteristics'
  // areas by their first-order truncation: measured 1.2e-5 of the pulse pressure here, held to 1e-4.
  std::printf("measured: junction pressure jump at most %.2e of the pulse pressure\n", worst_jump / pulse);
  EXPECT_LT(worst_jump, 1e-4 * pulse);
  const double q_in = mean_of(r.vessels[0].series[0].q);
  // Sampled mean of the piecewise-linear input vs its exact mean: O(Δt²) ~ 1e-8 relative.
  EXPECT_NEAR(q_in, inflow.mean(), 1e-6 * inflow.mean());
  // Over a periodic cycle the stored volume returns to its start (test_solver_mass_balance holds
  // the scheme to round-off); here the outflow equals the inflow less what the last period stored.
  EXPECT_NEAR(r.mass_balance.outflow, r.mass_balance.inflow - r.mass_balance.storage, 1e-9 * q_in);
}

TEST_F(SolverVerification, JunctionNewtonConvergesForTrifurcation) {
  for (JunctionPressure continuity : {JunctionPressure::kStatic, JunctionPressure::kTotal}) {
    const Network network = junction_network(3);
    SolverParameters p = junction_parameters();
    p.numerics.junction_pressure = continuity;
    SimulationOptions options;
    options.fixed_periods = 3;
    const SimulationResult r = simulate(network, p, harmonic_inflow(0.8), options);
    // Newton from the previous step's pressure converges quadratically: a handful of iterations.
    EXPECT_LE(r.max_junction_iterations[0], 6);
    EXPECT_GE(r.max_junction_iterations[0], 1);
    const PointSeries& parent = r.vessels[0].series[2];
    for (std::size_t m = 0; m < parent.q.size(); ++m) {
      double out = 0.0;
      for (int d = 1; d <= 3; ++d) {
        const PointSeries& s = r.vessels[d].series[0];
        out += s.q[m];
        if (continuity == JunctionPressure::kTotal) {
          // As for static continuity, up to the end areas' volume balance (see above).
          const double rho = p.blood.density_g_per_cm3;
          const double up = parent.q[m] / parent.a[m], ud = s.q[m] / s.a[m];
          ASSERT_NEAR(s.p[m] + 0.5 * rho * ud * ud, parent.p[m] + 0.5 * rho * up * up, 1e-5 * parent.p[m]);
        }
      }
      ASSERT_NEAR(parent.q[m], out, 1e-9 * (1.0 + std::abs(parent.q[m]) * 2.0));
    }
  }
}

}  // namespace
}  // namespace hepaflow::solver
