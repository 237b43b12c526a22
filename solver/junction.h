// A junction of one parent and any number of daughters. Unknowns: the area and flow at the parent's
// outlet and at each daughter's inlet at the new time level. Equations: each vessel's outgoing Riemann
// invariant (solver/boundary.h), flow conservation q_p = Σ q_d, and continuity of the static pressure
// p (the paper's junction condition) or of the total pressure p + ρu²/2. Given the common pressure P,
// every area follows from its tube law (static) or a monotone scalar equation (total), and every flow
// from its invariant, so the system reduces to one equation g(P) = q_p − Σ q_d = 0 with g' < 0 for
// subcritical flow, solved by Newton to |g| < tol·(Σ|q| + 1 mL/s). CGS units.
#pragma once

#include <array>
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

  // Once conserve_end_volumes (solver/boundary.h) has replaced each end area that solve() set by its
  // half cell's mass balance, moves those areas to a common pressure again, keeping their total
  // volume. solve()'s flows conserve flow at the junction, so the half cells' total volume is already
  // exact; but each cell's own balance moved its area off the pressure that solve() matched, a jump of
  // O(Δx²) at every junction and step that, summed, shifts the mean pressure of short vessels. The
  // flux through each end over the step, its half cell's volume change over Δt plus its interior flux,
  // still adds up to zero over the junction. Exact in volume, to O(jump²) in pressure; no iteration.
  void balance_volumes();

  int parent_id() const { return branches_.front().vessel->id; }
  // Newton iterations of the last solve (a run keeps the most in SimulationResult).
  int last_iterations() const { return last_iterations_; }
  // The last two converged pressures, from which Newton's first guess at the next step is
  // extrapolated (dyn/cm^2; NaN before the first solves): a run continuing another (warm start)
  // continues from its guess too.
  std::array<double, 2> pressure_guess() const;
  void set_pressure_guess(const std::array<double, 2>& pressures);

 private:
  struct Branch {
    VesselModel* vessel = nullptr;
    int point_idx = 0;               // n−1 for the parent, 0 for a daughter
    double sign = 1.0;               // +1: the parent (W1 = u + Φ), −1: a daughter (W2 = u − Φ)
    double invariant = 0.0;          // the outgoing invariant at the new level
    double area = 0.0;               // at the current iterate of the common pressure
    double flow = 0.0;               // A·(W − sign·Φ(A)) there
    double area_per_pressure = 0.0;  // dA/dP there (static or total pressure)
    double flow_per_pressure = 0.0;  // dq/dP there
  };
  // Sets the end points from the branches' areas and flows at the converged `pressure`.
  void accept(double pressure);
  // Area of a branch at common pressure P (static or total); false if the law has none.
  bool branch_area(Branch& b, double pressure, double rho, JunctionPressure continuity) const;

  std::vector<Branch> branches_;
  double pressure_ = 0.0;           // last converged pressure
  double previous_pressure_ = 0.0;  // the one before
  bool has_pressure_ = false, has_previous_ = false;
  int last_iterations_ = 0;
};

}  // namespace hepaflow::solver
