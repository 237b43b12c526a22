// A junction of one parent and any number of daughters. Unknowns: the area and flow at the parent's
// outlet and at each daughter's inlet at the new time level. Equations: each vessel's outgoing Riemann
// invariant (solver/boundary.h), flow conservation q_p = Σ q_d, and continuity of the static pressure
// p (the paper's junction condition) or of the total pressure p + ρu²/2. Given the common pressure P,
// every area follows from its tube law (static) or a monotone scalar equation (total), and every flow
// from its invariant, so the system reduces to one equation g(P) = q_p − Σ q_d = 0 with g' < 0 for
// subcritical flow, solved by Newton to |g| < tol·(Σ|q| + 1 mL/s). CGS units.
#pragma once

#include <vector>

#include "solver/model.h"

namespace hepaflow::solver {

class Junction {
 public:
  // `parent` ends at the junction; `daughters` start there.
  Junction(VesselModel* parent, const std::vector<VesselModel*>& daughters);

  // Sets the end points at the new level. An Error naming the junction (its parent vessel) and t_s if
  // Newton does not converge within `max_iterations`.
  void solve(double dt_s, double rho, JunctionPressure continuity, double tolerance, int max_iterations,
             double t_s);

  int parent_id() const { return branches_.front().vessel->id; }
  // Newton iterations of the last solve (a run keeps the most in SimulationResult).
  int last_iterations() const { return last_iterations_; }
  // The last converged pressure, Newton's first guess at the next step (dyn/cm^2; NaN before the
  // first solve): a run continuing another (warm start) continues from its guess too.
  double pressure_guess() const;
  void set_pressure_guess(double pressure);

 private:
  struct Branch {
    VesselModel* vessel;
    int point_idx;     // n−1 for the parent, 0 for a daughter
    double sign;       // +1: the parent (W1 = u + Φ), −1: a daughter (W2 = u − Φ)
    double invariant;  // the outgoing invariant at the new level
    double area;       // current iterate
  };
  // Area of a branch at common pressure P (static or total); false if the law has none.
  bool branch_area(Branch& b, double pressure, double rho, JunctionPressure continuity) const;

  std::vector<Branch> branches_;
  double pressure_ = 0.0;  // last converged pressure, the next initial guess
  bool has_pressure_ = false;
  int last_iterations_ = 0;
};

}  // namespace hepaflow::solver
