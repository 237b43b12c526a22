// Outlet conditions of terminal vessels, each written as p^{n+1} = a + b·q^{n+1} for the coming step
// (solver/boundary.h solves it with the outgoing invariant), then told the solved q. CGS units.
//   resistance:      p − p_v = R·q                                           (a = p_v, b = R)
//   RCR Windkessel:  p = p_c + R1·q,  C·dp_c/dt = q − (p_c − p_v)/R2, Crank–Nicolson in time, so that
//                    p_c^{n+1}(1 + k) = p_c^n(1 − k) + (Δt/C)((q^n + q^{n+1})/2 + p_v/R2), k = Δt/(2R2C)
//   structured tree: p − p_ref = Δt·Σ_j z_j q_{n−j} (solver/outlet_convolution.h), z from
//                    structured_tree_impulse_response at the solver's Δt (Olufsen et al. 2000).
#pragma once

#include <memory>
#include <vector>

#include "solver/impulse_cache.h"
#include "solver/outlet_convolution.h"
#include "solver/parameters.h"
#include "solver/structured_tree.h"

namespace hepaflow::solver {

// The structured tree that ends a terminal of outlet radius `r_out_cm`: the outlet's tree rooted at
// that radius, in the blood and at the period of `all`.
StructuredTreeParameters structured_tree_of(const OutletParameters& params, const SolverParameters& all,
                                            double r_out_cm);

// The outlet's resistance at zero frequency (p − p_ref)/q, dyn·s/cm^5, and its reference pressure
// (the pressure at zero flow), dyn/cm^2: known before any Δt is chosen.
double outlet_steady_resistance(const OutletParameters& params, const SolverParameters& all, double r_out_cm);
double outlet_reference_pressure(const OutletParameters& params, const SolverParameters& all);

// The memory of a terminal's outlet, for the estimate a run makes before it allocates
// (solver/simulation.h): what it holds through the run (a structured tree's impulse response and
// convolution, at `n_steps_per_period` samples), and the most its set-up holds besides while it is
// built (the impulse response's spectra, FFTW's planning and the tree's memo). Bytes.
struct OutletMemory {
  double held_bytes = 0.0;
  double setup_bytes = 0.0;
};
OutletMemory outlet_memory(const OutletParameters& params, const SolverParameters& all, double r_out_cm,
                           int n_steps_per_period, bool naive_convolution);

// What an outlet carries from one step to the next: the RCR capacitor's pressure (dyn/cm^2) and last
// flow, or the structured tree's past flows (OutletConvolution::past_flows); nothing for a resistance.
struct OutletState {
  OutletKind kind = OutletKind::kResistance;
  double p_c = 0.0, q_last = 0.0;
  std::vector<double> past_flows;
};

class Outlet {
 public:
  // `dt_s` and `n_steps_per_period` are the solver's; `r_out_cm` the terminal's outlet radius (the
  // tree's root); `q_initial` the flow assumed for all steps before t = 0.
  // A structured tree's impulse response comes from `impulse_cache` when one is given.
  Outlet(const OutletParameters& params, const SolverParameters& all, double r_out_cm, double dt_s,
         int n_steps_per_period, double q_initial, bool naive_convolution = false,
         ImpulseResponseCache* impulse_cache = nullptr);

  // p = a + b·q for the coming step (p in dyn/cm^2, q in cm^3/s).
  void affine(double& a, double& b) const;
  // Records the solved flow of the step.
  void commit(double q);
  // Restarts the outlet's history as if `q` had flowed for all past steps (steady state at q).
  void reset(double q);
  // The state after the last committed step, and continuing from one (of the same kind and, for a
  // structured tree, as many past flows as its impulse response has samples less one).
  OutletState state() const;
  void restore(const OutletState& state);
  // The RCR capacitor's pressure in the steady state of flow q, dyn/cm^2 (0 for other kinds).
  double steady_capacitor_pressure(double q) const {
    return kind_ == OutletKind::kRcr ? p_ref_ + r2_ * q : 0.0;
  }
  // The steady resistance (p − p_ref)/q at zero frequency, dyn·s/cm^5.
  double steady_resistance() const { return steady_resistance_; }
  // The pressure at which this outlet's flow is zero, dyn/cm^2.
  double reference_pressure() const { return p_ref_; }
  OutletKind kind() const { return kind_; }

 private:
  OutletKind kind_;
  double dt_;
  double p_ref_ = 0.0;  // p_v (RCR, resistance) or p_ref (structured tree)
  double r_ = 0.0;      // resistance, or R1
  double r2_ = 0.0;
  double c_ = 0.0;
  double p_c_ = 0.0;     // RCR capacitor pressure
  double q_last_ = 0.0;  // RCR: q^n
  double steady_resistance_ = 0.0;
  bool naive_ = false;
  std::vector<double> z_;  // structured tree: impulse response, kept for reset()
  std::unique_ptr<OutletConvolution> convolution_;
};

}  // namespace hepaflow::solver
