// The two-step (Richtmyer) Lax–Wendroff scheme for the interior points of one vessel, U = (A, q):
//   A_{j+1/2}^{n+1/2} = (A_j + A_{j+1})/2 − Δt/(2Δx)·(q_{j+1} − q_j)
//   q_{j+1/2}^{n+1/2} = (q_j + q_{j+1})/2 − Δt/(2Δx)·[(q²/A)_{j+1} − (q²/A)_j + Ā_{j+1/2}(p_{j+1} − p_j)/ρ]
//                       + Δt/4·(F_j + F_{j+1})
//   A_j^{n+1} = A_j − Δt/Δx·(q_{j+1/2} − q_{j−1/2})
//   q_j^{n+1} = q_j − Δt/Δx·[(q²/A)_{j+1/2} − (q²/A)_{j−1/2} + Ā_j(p_{j+1/2} − p_{j−1/2})/ρ]
//               + Δt/2·(F_{j+1/2} + F_{j−1/2})
// with F the friction, p = p(A; r0(x)) the wall law and Ā the mean of the two areas, second order in
// Δt and Δx (LeVeque, Finite Volume Methods for Hyperbolic Problems, 2002, §4.7; Olufsen et al.
// 2000). The pressure term is (A/ρ)·∂p/∂x itself, not the difference of the flux B(A, r0) and the
// taper source ∂B/∂r0·r0' that the conservative form writes (solver/model.h): those two are large
// (of order c²A) and cancel to the small pressure gradient of the flow, so their O(Δx²) errors do not
// cancel. In a tapered vessel that made a pressure drop of its own, up to 0.3 mmHg in real portal
// veins of 5 mm (ten times their Poiseuille drop), and at rest with a uniform pressure this form
// stays at rest exactly. Continuity stays conservative (mass is what must be exact); momentum in a
// tapered tube is not conserved anyway. Units CGS. Writes area_next and flow_next at j = 1..n−2; the
// end points are set by the boundary conditions.
#pragma once

#include "solver/model.h"

namespace hepaflow::solver {

void lax_wendroff_interior(VesselModel& vessel, double dt_s, double rho);

}  // namespace hepaflow::solver
