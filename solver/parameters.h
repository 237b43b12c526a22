// The solver's parameter file (TOML): blood, wall law and stiffness, reference pressure, period,
// velocity profile, outlet conditions and numerics. All values are CGS (cm, g, s; resistances in
// dyn·s/cm^5, compliances in cm^5/dyn) except pressures, which are given in mmHg like the paper.
//
//   [blood]     density_g_per_cm3, viscosity_g_per_cm_s
//   [wall]      law = "olufsen" | "sqrt_area", k1.., k2.., k3.., young_modulus.., thickness_cm, p0_mmHg
//   [flow]      period_s, profile = "stokes" | "power_law", gamma
//   [outlet]    the default outlet of every terminal: kind = "structured_tree" | "rcr" | "resistance"
//   [numerics]  grid = "wavelength" | "points_per_cm", harmonics, points_per_wavelength, cfl, ...
//   [vessels.<id>]    per-vessel wall overrides (any [wall] key)
//   [terminals.<id>]  per-terminal outlet overrides (any [outlet] key)
//
// Unknown keys are errors naming the key (pipeline/options.h).
#pragma once

#include <array>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <utility>

#include "solver/structured_tree.h"

namespace hepaflow::solver {

inline constexpr double kDynPerCm2PerMmHg = 1333.22387415;  // 1 mmHg in dyn/cm^2
inline constexpr double kPaPerDynPerCm2 = 0.1;              // 1 dyn/cm^2 = 0.1 Pa

struct BloodParameters {
  double density_g_per_cm3 = 1.057;     // ρ (paper table 3)
  double viscosity_g_per_cm_s = 0.032;  // μ (paper table 3)

  template <class F>
  void fields(F& f) {
    f("density_g_per_cm3", density_g_per_cm3, "blood density rho, g/cm^3");
    f("viscosity_g_per_cm_s", viscosity_g_per_cm_s, "blood dynamic viscosity mu, g/(cm s)");
  }
  void check(const std::filesystem::path& file) const;
};

enum class WallLaw {
  kOlufsen,   // p − p0 = (4/3)(Eh/r0)(1 − sqrt(A0/A)), Eh/r0 = k1·exp(k2·r0) + k3
  kSqrtArea,  // p − p0 = β(sqrt(A) − sqrt(A0)), β = (4/3)·sqrt(π)·E·h/A0
};
inline std::array<std::pair<WallLaw, const char*>, 2> enum_names(WallLaw /*tag*/) {
  return {{{WallLaw::kOlufsen, "olufsen"}, {WallLaw::kSqrtArea, "sqrt_area"}}};
}

struct WallParameters {
  WallLaw law = WallLaw::kOlufsen;         // tube law
  double k1_g_per_cm_s2 = 2e6;             // Eh/r0 = k1·exp(k2·r0) + k3 (olufsen law)
  double k2_per_cm = -25.0;                // exponent of the stiffness law, 1/cm
  double k3_g_per_cm_s2 = 3e5;             // asymptotic stiffness Eh/r0 of large vessels
  double young_modulus_g_per_cm_s2 = 4e6;  // E (sqrt_area law), g/(cm s^2) = dyn/cm^2 = 0.1 Pa
  double thickness_cm = 0.1;               // wall thickness h (sqrt_area law)
  double p0_mmHg = 0.0;                    // reference pressure at which A = A0 = π r0^2

  template <class F>
  void fields(F& f) {
    f("law", law, "tube law");
    f("k1_g_per_cm_s2", k1_g_per_cm_s2, "Eh/r0 = k1 exp(k2 r0) + k3: k1, g/(cm s^2) (olufsen law)");
    f("k2_per_cm", k2_per_cm, "Eh/r0 = k1 exp(k2 r0) + k3: k2, 1/cm (olufsen law)");
    f("k3_g_per_cm_s2", k3_g_per_cm_s2, "Eh/r0 = k1 exp(k2 r0) + k3: k3, g/(cm s^2) (olufsen law)");
    f("young_modulus_g_per_cm_s2", young_modulus_g_per_cm_s2,
      "Young's modulus E, g/(cm s^2) (sqrt_area law)");
    f("thickness_cm", thickness_cm, "wall thickness h, cm (sqrt_area law)");
    f("p0_mmHg", p0_mmHg, "reference pressure p0 at which A = pi r0^2, mmHg");
  }
  void check(const std::filesystem::path& file, const std::string& item) const;
  // (4/3)·Eh/r0 in dyn/cm^2 at radius r0, and its derivative with respect to r0.
  double stiffness(double r0_cm) const;
  double stiffness_derivative(double r0_cm) const;
};

enum class VelocityProfile {
  kStokes,    // flat core with a linear Stokes boundary layer of thickness δ = sqrt(νT/2π) (paper)
  kPowerLaw,  // u ∝ 1 − (r/R)^γ; γ = 2 is Poiseuille
};
inline std::array<std::pair<VelocityProfile, const char*>, 2> enum_names(VelocityProfile /*tag*/) {
  return {{{VelocityProfile::kStokes, "stokes"}, {VelocityProfile::kPowerLaw, "power_law"}}};
}

struct FlowParameters {
  double period_s = 0.615;                             // cardiac period T
  VelocityProfile profile = VelocityProfile::kStokes;  // friction and wall shear stress model
  double gamma = 9.0;                                  // power-law exponent γ (power_law profile)

  template <class F>
  void fields(F& f) {
    f("period_s", period_s, "cardiac period T, s (also sets the Stokes layer thickness)");
    f("profile", profile, "velocity profile for friction and wall shear stress");
    f("gamma", gamma, "power-law profile exponent gamma (2 = Poiseuille)");
  }
  void check(const std::filesystem::path& file) const;
};

enum class OutletKind { kStructuredTree, kRcr, kResistance };
inline std::array<std::pair<OutletKind, const char*>, 3> enum_names(OutletKind /*tag*/) {
  return {{{OutletKind::kStructuredTree, "structured_tree"},
           {OutletKind::kRcr, "rcr"},
           {OutletKind::kResistance, "resistance"}}};
}

struct OutletParameters {
  OutletKind kind = OutletKind::kStructuredTree;  // boundary condition at the outlet
  double r1_dyn_s_per_cm5 = 1000.0;               // RCR: proximal resistance R1
  double r2_dyn_s_per_cm5 = 10000.0;              // RCR: distal resistance R2 (parallel to C)
  double c_cm5_per_dyn = 1e-4;                    // RCR: compliance C
  double resistance_dyn_s_per_cm5 = 10000.0;      // resistance outlet: p − p_venous = R·q
  double p_venous_mmHg = 0.0;                     // RCR and resistance: pressure downstream
  // Structured tree: its own parameters; its root radius, blood and period are not read here but
  // set from the terminal vessel, [blood] and [flow] (structured_tree_of, solver/outlets.h).
  StructuredTreeParameters tree;
  // Structured tree: the convolution gives p − p_ref; p_ref is the wall law's p0 unless set here.
  std::optional<double> p_ref_mmHg;

  template <class F>
  void fields(F& f) {
    f("kind", kind, "outlet boundary condition");
    f("r1_dyn_s_per_cm5", r1_dyn_s_per_cm5, "RCR proximal resistance R1, dyn s/cm^5");
    f("r2_dyn_s_per_cm5", r2_dyn_s_per_cm5, "RCR distal resistance R2, dyn s/cm^5");
    f("c_cm5_per_dyn", c_cm5_per_dyn, "RCR compliance C, cm^5/dyn");
    f("resistance_dyn_s_per_cm5", resistance_dyn_s_per_cm5, "pure resistance R, dyn s/cm^5");
    f("p_venous_mmHg", p_venous_mmHg, "pressure downstream of an RCR or resistance outlet, mmHg");
    tree.fields(f);
    f("p_ref_mmHg", p_ref_mmHg, "structured tree: pressure the convolution adds to (default: p0), mmHg");
  }
  void check(const std::filesystem::path& file, const std::string& item) const;
};

enum class JunctionPressure { kStatic, kTotal };
inline std::array<std::pair<JunctionPressure, const char*>, 2> enum_names(JunctionPressure /*tag*/) {
  return {{{JunctionPressure::kStatic, "static"}, {JunctionPressure::kTotal, "total"}}};
}

enum class GridSpacing {
  // Each vessel's Δx a fraction of the shortest wavelength that matters in it: Δx = c0·T/(K·m), c0 its
  // slowest reference wave speed, K the harmonics resolved, m the points per wavelength of the K-th.
  kWavelength,
  kPointsPerCm,  // the same number of points per cm in every vessel
};
inline std::array<std::pair<GridSpacing, const char*>, 2> enum_names(GridSpacing /*tag*/) {
  return {{{GridSpacing::kWavelength, "wavelength"}, {GridSpacing::kPointsPerCm, "points_per_cm"}}};
}

struct NumericsParameters {
  // A parameter file that sets points_per_cm and not grid gets grid = points_per_cm (read_parameters),
  // so that files written before the wavelength grid keep their grid.
  GridSpacing grid = GridSpacing::kWavelength;
  // The wavelength grid: the inflows of the liver and of the systemic arteries carry next to nothing
  // above their 20th harmonic, and 10 points per wavelength of that harmonic keep the periodic
  // solution within 0.5% RMS of a converged grid (bench/bench_solver_accuracy.cpp).
  int harmonics = 20;
  double points_per_wavelength = 10.0;
  // ... and a tapered vessel gets intervals enough that r0 changes by at most this fraction from one
  // grid point to the next (0: no limit). 0.05: a real hepatic vein widening 1.7 -> 3.4 mm over 35 mm
  // on 5 points went supercritical at its inlet within a period, on 21 it runs.
  double max_taper_per_interval = 0.05;
  double points_per_cm = 10.0;  // grid = points_per_cm: grid resolution along each vessel
  int min_points = 5;           // fewest grid points of a vessel (short vessels)
  double cfl = 0.5;             // Δt = cfl·min(Δx/c0) at the reference state, rounded so T/Δt is whole
  // Structured trees: Z(ω) at every harmonic up to twice this, above at a relative spacing of 1/this
  // and interpolated (structured_tree_impulse_response); 0 evaluates all N/2 + 1. About fifty tree
  // evaluations per outlet instead of thousands, the first 16 harmonics exact; the periodic solution
  // agrees with that of 16 (every harmonic of the grid's 20 exact) to 2e-5 of the range on the
  // 9-vessel case, the phantom's trees and a real portal vein, and its set-up takes a third less
  // (bench/bench_solver_accuracy.cpp --grid 20:10:5:8).
  int impedance_harmonics = 8;
  double periodicity_tolerance = 1e-3;  // max|p_k − p_{k−1}| at the inlet over the pulse pressure
  // ... and the volume the network stored over the period, over the volume that flowed in: periodic
  // means that outflow equals inflow to this fraction.
  double storage_tolerance = 1e-6;
  double pulse_floor_mmHg = 1.0;      // the pulse pressure used in that ratio is at least this
  int min_periods = 2;                // periods always run
  int max_periods = 60;               // an Error if not periodic by then
  double junction_tolerance = 1e-10;  // Newton stops when |flow imbalance| < tol·(sum of |q| + 1 mL/s)
  int junction_max_iterations = 50;   // an Error naming the junction if not converged
  JunctionPressure junction_pressure = JunctionPressure::kStatic;  // continuity of p or of p + ρu²/2
  double momentum_coefficient = 1.0;  // only 1 (flat-profile momentum flux) is supported
  // Limits on the size of a run, checked before anything is allocated: a mistyped points_per_cm or a
  // network of millions of vessels is refused with the estimate instead of exhausting the machine.
  double max_grid_points = 5e6;
  double max_memory_mb = 8000.0;

  template <class F>
  void fields(F& f) {
    f("grid", grid, "how each vessel's grid spacing is chosen");
    f("harmonics", harmonics, "grid = wavelength: highest harmonic of the period resolved");
    f("points_per_wavelength", points_per_wavelength,
      "grid = wavelength: grid points per wavelength of that harmonic");
    f("max_taper_per_interval", max_taper_per_interval,
      "grid = wavelength: most relative change of a tapered vessel's radius between grid points (0: any)");
    f("points_per_cm", points_per_cm, "grid = points_per_cm: grid points per cm of vessel length");
    f("min_points", min_points, "fewest grid points per vessel");
    f("cfl", cfl, "Courant number of the reference state (0 < cfl < 1)");
    f("impedance_harmonics", impedance_harmonics,
      "structured trees: Z at every harmonic up to this, sparser and interpolated above (0: all)");
    f("periodicity_tolerance", periodicity_tolerance,
      "stop when max |p_k - p_(k-1)| at the inlet / pulse pressure is below this");
    f("storage_tolerance", storage_tolerance,
      "and stop only when the volume stored over the period / the volume that flowed in is below this");
    f("pulse_floor_mmHg", pulse_floor_mmHg, "lower bound of the pulse pressure in that ratio, mmHg");
    f("min_periods", min_periods, "periods always simulated");
    f("max_periods", max_periods, "most periods simulated before giving up");
    f("junction_tolerance", junction_tolerance, "relative tolerance of the junction Newton iteration");
    f("junction_max_iterations", junction_max_iterations, "most Newton iterations per junction and step");
    f("junction_pressure", junction_pressure, "pressure continuity at junctions: static or total");
    f("momentum_coefficient", momentum_coefficient, "momentum flux coefficient alpha (only 1)");
    f("max_grid_points", max_grid_points, "refuse a run with more grid points than this (all vessels)");
    f("max_memory_mb", max_memory_mb, "refuse a run whose memory estimate exceeds this, MB");
  }
  void check(const std::filesystem::path& file) const;
};

struct SolverParameters {
  BloodParameters blood;
  WallParameters wall;
  FlowParameters flow;
  OutletParameters outlet;
  NumericsParameters numerics;
  std::map<int, WallParameters> vessel_walls;        // per-vessel overrides of `wall`
  std::map<int, OutletParameters> terminal_outlets;  // per-terminal overrides of `outlet`

  const WallParameters& wall_of(int vessel_id) const;
  const OutletParameters& outlet_of(int vessel_id) const;
  void check(const std::filesystem::path& file) const;
};

// Reads and checks a parameter file; every problem is an Error naming the file and the key.
SolverParameters read_parameters(const std::filesystem::path& file);

}  // namespace hepaflow::solver
