// Mass conservation of the discrete solver on tapered vessels and trees, for both wall laws: the
// network's outflow equals its inflow and every vessel passes on what it receives, over a periodic
// cycle. The interior Lax–Wendroff update is conservative; the ends are made so by the half-cell
// volume balance of solver/boundary.h (conserve_end_volumes). Without it the characteristics' first-
// order truncation at tapered ends created or destroyed volume: +0.15% to +24% of the inflow on real
// trees, and the tests below fail by orders of magnitude.
#include <gtest/gtest.h>
#include <malloc.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "pipeline/error.h"
#include "pipeline/progress.h"
#include "solver/inflow.h"
#include "solver/outlets.h"
#include "solver/parameters.h"
#include "solver/simulation.h"
#include "tests/solver/solver_test_util.h"

namespace hepaflow::solver {
namespace {

using testing::murray_tree;
using testing::single_vessel;

class SolverMassBalance : public ::testing::Test {
 protected:
  void SetUp() override { Progress::set_quiet(true); }
};

InflowWaveform pulsatile_inflow(double mean_ml_s, double period_s) {
  std::vector<double> t, q;
  for (int i = 0; i <= 400; ++i) {
    const double w = 2.0 * std::numbers::pi * i / 400.0;
    t.push_back(period_s * i / 400.0);
    q.push_back(mean_ml_s * (1.0 + 0.7 * std::sin(w) + 0.2 * std::sin(2.0 * w)));
  }
  return InflowWaveform(t, q, period_s);
}

// The paper's stiffness law (olufsen) or a sqrt_area wall of c0 ≈ 600 cm/s, Stokes friction, and the
// periodicity test waiting until the volume stored over a period is below 1e-7 of what flowed in
// (numerics.storage_tolerance, default 1e-6): what is left above that is the scheme's own imbalance.
SolverParameters parameters(WallLaw law, OutletKind outlet) {
  SolverParameters p =
      law == WallLaw::kSqrtArea ? testing::sqrt_area_parameters(600.0, 0.2, 0.8) : SolverParameters{};
  p.wall.law = law;
  p.wall.p0_mmHg = 10.0;
  p.flow.period_s = 0.8;
  p.outlet.kind = outlet;
  p.outlet.r1_dyn_s_per_cm5 = 2000.0;
  p.outlet.r2_dyn_s_per_cm5 = 20000.0;
  p.outlet.c_cm5_per_dyn = 1e-5;
  p.outlet.resistance_dyn_s_per_cm5 = 20000.0;
  p.numerics.storage_tolerance = 1e-7;
  p.numerics.max_periods = 400;
  return p;
}

const char* law_name(WallLaw law) { return law == WallLaw::kOlufsen ? "olufsen" : "sqrt_area"; }

// Checks the network's and every vessel's balance; `label` names the case in failures.
void expect_conserved(const Network& network, const SimulationResult& r, const std::string& label) {
  const double inflow = r.mass_balance.inflow;
  ASSERT_GT(inflow, 0.0) << label;
  // The discrete identity, whatever the periodicity: inflow − outflow = storage, to round-off (the
  // junctions' Kirchhoff residual is below 1e-10 of the flow scale; sums over ~1e4 steps).
  EXPECT_NEAR(r.mass_balance.inflow - r.mass_balance.outflow, r.mass_balance.storage, 1e-9 * inflow) << label;
  // The bounds in the periodic state: the network to 1e-6, each vessel to 1e-6 of the inflow.
  EXPECT_LT(r.mass_balance.relative_imbalance(), 1e-6) << label;
  double worst = 0.0;
  for (const VesselResult& v : r.vessels) worst = std::max(worst, std::abs(v.mean_q_in - v.mean_q_out));
  EXPECT_LT(worst, 1e-6 * inflow) << label;
  std::printf(
      "measured: %-34s %3zu vessels %3d periods  |out/in - 1| %.2e  worst vessel |in - out| %.2e of "
      "the inflow\n",
      label.c_str(), network.vessels.size(), r.n_periods, r.mass_balance.relative_imbalance(),
      worst / inflow);
}

TEST_F(SolverMassBalance, SingleTaperedVesselsNarrowingAndWidening) {
  for (WallLaw law : {WallLaw::kOlufsen, WallLaw::kSqrtArea}) {
    for (auto [r_in, r_out] : {std::pair{0.3, 0.15}, std::pair{0.15, 0.3}}) {
      const SolverParameters p = parameters(law, OutletKind::kRcr);
      const Network network = single_vessel(10.0, r_in, r_out);
      const SimulationResult r = simulate(network, p, pulsatile_inflow(3.0, p.flow.period_s));
      expect_conserved(network, r,
                       std::string(law_name(law)) + (r_in > r_out ? " narrowing" : " widening") + " vessel");
    }
  }
}

TEST_F(SolverMassBalance, TaperHeavyTreeWithEveryOutletKind) {
  // 15 vessels each tapering to 60% of its inlet radius (real centerlines give such vessels where a
  // radius estimate falls along a vessel), 12 radii long.
  const Network network = murray_tree("tapered", 0.5, 7, 12.0, 0.6);
  for (WallLaw law : {WallLaw::kOlufsen, WallLaw::kSqrtArea}) {
    for (OutletKind outlet : {OutletKind::kRcr, OutletKind::kStructuredTree}) {
      SolverParameters p = parameters(law, outlet);
      p.outlet.r1_dyn_s_per_cm5 = 20000.0;
      p.outlet.r2_dyn_s_per_cm5 = 200000.0;
      p.outlet.c_cm5_per_dyn = 1e-6;
      p.outlet.tree.r_min_cm = 0.02;
      p.outlet.tree.lrr = 20.0;
      // On the uniform grid, where this tree reaches periodicity in half the time of the wavelength
      // grid (TheTaperHeavyTreeRunsOnTheWavelengthGrid runs it there).
      p.numerics.grid = GridSpacing::kPointsPerCm;
      const SimulationResult r = simulate(network, p, pulsatile_inflow(4.0, p.flow.period_s));
      expect_conserved(network, r,
                       std::string(law_name(law)) +
                           (outlet == OutletKind::kRcr ? " RCR" : " structured-tree") + " tapered tree");
    }
  }
}

TEST_F(SolverMassBalance, TheTaperHeavyTreeRunsOnTheWavelengthGrid) {
  // The taper-heavy tree with RCR outlets turned supercritical at a terminal's outlet within its first
  // period on the wavelength grid, even with the taper rule's intervals, and was run again on the
  // uniform grid (simulate's grid fallback, which stays for runs that blow up). The cause was the
  // boundary characteristic written in A with the foot's area interpolated linearly in a tapering
  // r0(x) (solver/boundary.cpp); in pressure and velocity the tree runs on the wavelength grid, even
  // without the taper rule (5 points for a vessel narrowing to 60%), and conserves mass.
  const Network network = murray_tree("tapered", 0.5, 7, 12.0, 0.6);
  SolverParameters p = parameters(WallLaw::kOlufsen, OutletKind::kRcr);
  p.outlet.r1_dyn_s_per_cm5 = 20000.0;
  p.outlet.r2_dyn_s_per_cm5 = 200000.0;
  p.outlet.c_cm5_per_dyn = 1e-6;
  SimulationOptions no_fallback;
  no_fallback.grid_fallback = false;
  for (const double max_taper : {0.05, 0.0}) {
    p.numerics.max_taper_per_interval = max_taper;
    const SimulationResult r = simulate(network, p, pulsatile_inflow(4.0, p.flow.period_s), no_fallback);
    EXPECT_TRUE(r.plan.warnings.empty()) << r.plan.warnings.front();
    expect_conserved(network, r,
                     "tapered tree on the wavelength grid, max taper " + std::to_string(max_taper));
  }
}

TEST_F(SolverMassBalance, IdentityHoldsInEveryPeriodNotOnlyWhenPeriodic) {
  // Two periods from rest, far from periodic: the stored volume is large, and inflow − outflow still
  // equals it to round-off.
  const SolverParameters p = parameters(WallLaw::kOlufsen, OutletKind::kRcr);
  const Network network = murray_tree("tapered", 0.5, 7, 12.0, 0.6);
  SimulationOptions options;
  options.initial_state = InitialState::kRest;
  options.fixed_periods = 2;
  const SimulationResult r = simulate(network, p, pulsatile_inflow(4.0, p.flow.period_s), options);
  const MassBalance& b = r.mass_balance;
  EXPECT_GT(std::abs(b.storage), 1e-3 * b.inflow);  // far from periodic indeed
  // Round-off and the junctions' Kirchhoff residual (1e-10 of the flow scale) only.
  EXPECT_NEAR(b.inflow - b.outflow, b.storage, 1e-9 * b.inflow);
  double per_vessel = 0.0;
  for (const VesselResult& v : r.vessels) {
    per_vessel =
        std::max(per_vessel, std::abs(v.mean_q_in - v.mean_q_out - v.volume_change_cm3 / p.flow.period_s));
  }
  EXPECT_LT(per_vessel, 1e-10 * b.inflow);
}

// Runs too large for any machine are refused before allocation, with the estimate in the message
// (a mistyped points_per_cm of 1e9 used to allocate until the machine gave up).
TEST_F(SolverMassBalance, OversizedRunsAreRefusedBeforeAllocating) {
  SolverParameters p = parameters(WallLaw::kOlufsen, OutletKind::kRcr);
  const Network network = single_vessel(10.0, 0.3, 0.2);
  const InflowWaveform inflow = pulsatile_inflow(3.0, p.flow.period_s);
  p.numerics.grid = GridSpacing::kPointsPerCm;
  p.numerics.points_per_cm = 1e9;
  try {
    plan_simulation(network, p, inflow, {});
    FAIL() << "a 1e10-point grid was accepted";
  } catch (const hepaflow::Error& e) {
    EXPECT_EQ(e.item(), "numerics.max_grid_points");
    EXPECT_NE(std::string(e.what()).find("1e+10 points"), std::string::npos) << e.what();
  }
  p.numerics.points_per_cm = 10.0;
  p.numerics.max_memory_mb = 1e-3;
  try {
    simulate(network, p, inflow);
    FAIL() << "a run over the memory limit was accepted";
  } catch (const hepaflow::Error& e) {
    EXPECT_EQ(e.item(), "numerics.max_memory_mb");
  }
}

// A root (1 cm, radius 0.5 cm) feeding `n_outlets` daughters (0.5 cm, radius 0.05 cm) at once: the
// "10000-outlet star" of scripts/bad_input_sweep.sh in centimetres, at any size.
Network star(int n_outlets) {
  Network n;
  n.name = "star";
  n.length_unit = LengthUnit::kCentimetre;
  std::vector<int> children;
  for (int i = 1; i <= n_outlets; ++i) children.push_back(i);
  n.vessels.push_back(testing::make_vessel(0, std::nullopt, children, 1.0, 0.5, 0.5));
  for (int i = 1; i <= n_outlets; ++i)
    n.vessels.push_back(testing::make_vessel(i, 0, {}, 0.5, 0.05, 0.05, 1.0));
  return n;
}

// The bytes of the process's address space (the first field of /proc/self/statm, in pages).
double mapped_bytes() {
  double pages = 0.0;
  std::ifstream("/proc/self/statm") >> pages;
  return pages * static_cast<double>(sysconf(_SC_PAGESIZE));
}

// `ulimit -v` for a scope: the soft address-space limit lowered to what is mapped now plus `room_bytes`
// (within the hard limit), and put back after.
class AddressSpaceLimit {
 public:
  explicit AddressSpaceLimit(double room_bytes) {
    getrlimit(RLIMIT_AS, &saved_);
    rlimit lowered = saved_;
    lowered.rlim_cur = static_cast<rlim_t>(mapped_bytes() + room_bytes);
    if (saved_.rlim_max != RLIM_INFINITY) lowered.rlim_cur = std::min(lowered.rlim_cur, saved_.rlim_max);
    setrlimit(RLIMIT_AS, &lowered);
  }
  ~AddressSpaceLimit() { setrlimit(RLIMIT_AS, &saved_); }
  AddressSpaceLimit(const AddressSpaceLimit&) = delete;
  AddressSpaceLimit& operator=(const AddressSpaceLimit&) = delete;

 private:
  rlimit saved_{};
};

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kAddressSanitizer = true;  // its shadow memory and allocator make both tests below moot
#else
constexpr bool kAddressSanitizer = false;
#endif

// Issue 16 (found by scripts/bad_input_sweep.sh): `solve` on a star of 10 000 structured-tree outlets
// under a 4 GB address-space limit (ulimit -v) aborted inside FFTW after 34 s: its estimate, 5 GB, left
// out a sixth of what each outlet holds and nothing compared it with what the process may allocate.
// The plan now refuses such a run before anything is allocated, with the estimate, and lets it run
// where the limit leaves room for it.
TEST_F(SolverMassBalance, RunBeyondTheAddressSpaceLimitIsRefusedBeforeAllocating) {
  if (kAddressSanitizer) GTEST_SKIP() << "AddressSanitizer maps terabytes of shadow memory";
  const Network network = star(1000);
  const SolverParameters p = parameters(WallLaw::kOlufsen, OutletKind::kStructuredTree);
  const InflowWaveform inflow = pulsatile_inflow(3.0, p.flow.period_s);
  const SimulationPlan plan = plan_simulation(network, p, inflow, {});
  ASSERT_GT(plan.memory_bytes, 50e6) << "the outlets' histories make the run large";
  {
    const AddressSpaceLimit limit(0.5 * plan.memory_bytes);
    try {
      plan_simulation(network, p, inflow, {});
      FAIL() << "a run of twice the address space left was accepted";
    } catch (const hepaflow::Error& e) {
      EXPECT_EQ(e.item(), "memory estimate");
      const std::string message = e.what();
      EXPECT_NE(message.find("the run would hold about "), std::string::npos) << message;
      EXPECT_NE(message.find("1000 outlets"), std::string::npos) << message;
      EXPECT_NE(message.find("address-space limit (ulimit -v)"), std::string::npos) << message;
    }
  }
  const AddressSpaceLimit roomy(2.0 * plan.memory_bytes);
  EXPECT_NO_THROW(plan_simulation(network, p, inflow, {}));
}

// The outlets' part of the estimate against what structured-tree outlets allocate (glibc's count of
// the heap bytes in use, mmapped blocks included). The estimate counts each buffer's size exactly and
// 16 kB for the two FFTW plans (4 to 13 kB measured): it must not fall short, and it stays within 20%
// (at 1000 samples the plans' margin is a tenth of the outlet).
TEST_F(SolverMassBalance, MemoryEstimateOfAnOutletCoversWhatItHolds) {
  if (kAddressSanitizer) GTEST_SKIP() << "AddressSanitizer's allocator is not glibc's";
  const SolverParameters p = parameters(WallLaw::kOlufsen, OutletKind::kStructuredTree);
  const auto bytes_in_use = [] {
    const struct mallinfo2 info = mallinfo2();
    return static_cast<double>(info.uordblks + info.hblkhd);
  };
  for (const int n_steps : {1000, 7816, 65536}) {
    SCOPED_TRACE(n_steps);
    const double dt_s = p.flow.period_s / n_steps;
    // FFTW's first plans of a size allocate the tables later plans of that size share.
    const Outlet first(p.outlet, p, 0.05, dt_s, n_steps, 1.0);
    constexpr int kOutlets = 8;
    const double before = bytes_in_use();
    std::vector<std::unique_ptr<Outlet>> outlets;
    for (int k = 0; k < kOutlets; ++k)
      outlets.push_back(std::make_unique<Outlet>(p.outlet, p, 0.05, dt_s, n_steps, 1.0));
    const double held_bytes = (bytes_in_use() - before) / kOutlets;
    const double estimate_bytes = outlet_memory(p.outlet, p, 0.05, n_steps, false).held_bytes;
    EXPECT_LE(held_bytes, estimate_bytes);
    EXPECT_GE(held_bytes, 0.8 * estimate_bytes);
  }
}

// A terminal at or below its structured tree's r_min gets a one-segment tree (zero terminal
// impedance): allowed, since the tree is defined, but stated before any step, naming the vessel.
TEST_F(SolverMassBalance, StructuredTreeAtItsMinimumRadiusIsStated) {
  SolverParameters p = parameters(WallLaw::kOlufsen, OutletKind::kStructuredTree);
  const Network network = single_vessel(10.0, 0.3, 0.2);
  p.outlet.tree.r_min_cm = 0.25;  // above the outlet radius 0.2 cm
  const SimulationPlan plan = plan_simulation(network, p, pulsatile_inflow(3.0, p.flow.period_s), {});
  ASSERT_FALSE(plan.warnings.empty());
  EXPECT_NE(plan.warnings.back().find("outlet of vessel 0: r_min (0.25 cm) is not below the outlet radius"),
            std::string::npos)
      << plan.warnings.back();
}

}  // namespace
}  // namespace hepaflow::solver
