// Boundary points of a vessel: the Riemann invariant that leaves the vessel through an end is traced
// back along its characteristic to the previous time level (linear interpolation at the foot, its
// sources integrated with one Euler step), and combined there with one physical condition (prescribed
// flow, an outlet's p = a + b·q, or a junction). Invariants u ± Φ(A) as in solver/model.h; CGS units.
// In a tapered vessel the characteristic relation is taken in pressure and velocity (boundary.cpp).
// Reference: Alastruey et al., J Biomech 2009 ("characteristic extrapolation"); Olufsen et al. 2000.
#pragma once

#include "solver/model.h"

namespace hepaflow::solver {

// The invariant leaving through `end` at the new time level: W1 = u + Φ at the outlet, W2 = u − Φ at
// the inlet. Call it once lax_wendroff_interior has stepped the vessel's interior for that level: a
// tapered vessel's boundary reads the end pressures that step recorded. An Error naming the vessel and
// `t_s` if the flow there is not subcritical (|u| ≥ c); a CflViolation (solver/model.h) if the foot
// lies beyond the first cell.
double outgoing_invariant(const VesselModel& vessel, OutletEnd end, double dt_s, double rho, double t_s);

// Sets the inlet point (j = 0) of `vessel` at the new level from the prescribed flow q and W2.
void apply_inflow(VesselModel& vessel, double q, double w2, double rho, double t_s);

// Sets the outlet point (j = n−1) at the new level from p = a + b·q and W1 (b ≥ 0). Returns q.
double apply_affine_outlet(VesselModel& vessel, double a, double b, double w1, double rho, double t_s);

// Replaces the areas of both end points at the new level by the mass balance of their half cells,
// once the boundary conditions have set the end flows:
//   (Δx/2)·(A_0^{n+1} − A_0^n)         = Δt·(q̄_0 − q_{1/2}^{n+1/2})
//   (Δx/2)·(A_{N}^{n+1} − A_{N}^n)     = Δt·(q_{N−1/2}^{n+1/2} − q̄_N),   q̄ = (q^n + q^{n+1})/2.
// With the interior's conservative update this makes the vessel's volume (trapezoidal over the grid)
// change by exactly Δt·(q̄_0 − q̄_N) per step, so that in a periodic state the mean flows at the two
// ends are equal to round-off. The characteristics alone do not conserve mass: their first-order
// truncation, which grows with the taper, appears as a net source at each end (up to a quarter of the
// inflow on taper-heavy trees). The characteristics still give the end flows and the coupling.
void conserve_end_volumes(VesselModel& vessel, double dt_s);

}  // namespace hepaflow::solver
