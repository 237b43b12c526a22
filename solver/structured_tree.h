// Olufsen's structured tree: the input impedance of an asymmetric binary tree of small vessels that
// ends every terminal vessel of a network (Olufsen et al., Ann Biomed Eng 28:1281, 2000; the paper's
// section "One Dimensional Fluid Dynamics Model"). The time-domain solver sees a tree only through
// its impulse response (solver/outlets.h convolves the outlet flow with it); the impedance command
// prints Z(ω) itself.
//
// Units: CGS throughout (cm, g, s); impedance in dyn·s/cm^5 (= g/(cm^4·s)).
#pragma once

#include <complex>
#include <vector>

namespace hepaflow::solver {

// The one definition of a structured tree's parameters. The first seven describe the tree itself and
// are declared in fields() under the keys of a parameter file's [outlet] section (solver/parameters.h);
// the last four are what the tree hangs from, which the solver takes from the terminal vessel, [blood]
// and [flow], and the impedance command from its own flags.
struct StructuredTreeParameters {
  double alpha = 0.90;                  // daughter radius ratio (larger daughter)
  double beta = 0.60;                   // daughter radius ratio (smaller daughter)
  double lrr = 50.0;                    // segment length / radius
  double r_min_cm = 0.01;               // a segment with radius <= r_min ends in a zero terminal impedance
  double ks1_g_per_cm_s2 = 2e6;         // Eh/r0 = ks1·exp(ks2·r0) + ks3
  double ks2_per_cm = -25.0;            // exponent of that stiffness law
  double ks3_g_per_cm_s2 = 2e5;         // asymptotic stiffness of the largest segments
  double root_radius_cm = 0.1;          // radius of the tree's root (the terminal vessel's outlet radius)
  double density_g_per_cm3 = 1.057;     // blood density ρ
  double viscosity_g_per_cm_s = 0.032;  // blood viscosity μ
  double period_s = 0.615;              // cardiac period T

  // The tree's own parameters (pipeline/options.h), keys as in a parameter file's [outlet] section.
  template <class Fields>
  void fields(Fields& f) {
    f("alpha", alpha, "structured tree: radius ratio of the larger daughter (0 < alpha < 1)");
    f("beta", beta, "structured tree: radius ratio of the smaller daughter (0 < beta < 1)");
    f("lrr", lrr, "structured tree: segment length-to-radius ratio");
    f("r_min_cm", r_min_cm,
      "structured tree: a segment of radius <= r_min ends the tree (zero terminal impedance), cm");
    f("ks1_g_per_cm_s2", ks1_g_per_cm_s2,
      "structured tree stiffness Eh/r0 = ks1*exp(ks2*r0) + ks3: ks1, g/(cm*s^2)");
    f("ks2_per_cm", ks2_per_cm, "structured tree stiffness: ks2, 1/cm");
    f("ks3_g_per_cm_s2", ks3_g_per_cm_s2, "structured tree stiffness: ks3, g/(cm*s^2)");
  }

  void check() const;  // throws hepaflow::Error on non-physical values
};

// Input impedance Z(ω) at the root for each angular frequency (rad/s); ω = 0 gives the Poiseuille
// resistance of the tree.
std::vector<std::complex<double>> structured_tree_impedance(const StructuredTreeParameters& p,
                                                            const std::vector<double>& omega_rad_per_s);

// The impulse response z(t) over one period, sampled at n_samples points t_j = j·T/n_samples, so that
// p(t) = Σ_j z_j · q(t − t_j) · Δt with Δt = T/n_samples (z_j in dyn·s/cm^5 per s). Computed from
// Z(ω_k), ω_k = 2πk/T, by an inverse real FFT.
// It costs N/2 + 1 tree evaluations, each one pass over the distinct segments, so it grows with N and
// with the number of distinct segments (smaller r_min). Safe to call from several threads: FFTW
// planning holds fftw_planner_mutex() of solver/fftw_planner.h.
//
// With exact_harmonics = K > 0, Z is evaluated at every harmonic k ≤ K only; above K at harmonics
// spaced by at most k/K (a fixed relative spacing, so the count grows with log N instead of N) and
// linearly interpolated between them. Above the harmonics that a network's grid carries, Z only shapes
// what the grid cannot resolve, and the tree's impedance there is smooth: its waves are damped
// within the first segments. 0 evaluates every harmonic.
std::vector<double> structured_tree_impulse_response(const StructuredTreeParameters& p, int n_samples,
                                                     int exact_harmonics = 0);

// The most structured_tree_impulse_response(p, n_samples) holds at once besides the samples it
// returns: the impedance spectrum and its copy for the inverse FFT, FFTW's plan of that transform, and
// the memoised tree. For the memory estimate a run makes before it allocates (solver/simulation.h).
double impulse_response_setup_bytes(const StructuredTreeParameters& p, int n_samples);

// The same impedance by the plain recursion over every segment of the tree (no memo): cost grows
// with the number of segments, so it is for testing the memoised form only.
std::vector<std::complex<double>> structured_tree_impedance_plain(const StructuredTreeParameters& p,
                                                                  const std::vector<double>& omega_rad_per_s);

// Input impedance of one uniform segment (radius r_cm, length length_cm) loaded by z_load at its
// distal end, by Womersley theory (Olufsen et al. 2000, the structured-tree impedance):
//   Z_in = (i g^{-1} sin(ωL/c) + Z_L cos(ωL/c)) / (cos(ωL/c) + i g Z_L sin(ωL/c)),
//   c = sqrt(A0 (1 − F_J) / (ρ C)), g = c C, C = 3 A0 / (2 Eh/r0), F_J = 2 J1(w0) / (w0 J0(w0)),
//   w0 = i^{3/2} r sqrt(ω/ν). At ω = 0 its exact limit, Z = 8 μ L / (π r^4) + Z_L (Poiseuille in series).
std::complex<double> segment_input_impedance(const StructuredTreeParameters& p, double r_cm, double length_cm,
                                             double omega_rad_per_s, std::complex<double> z_load);

// 1 − F_J(w0) with F_J = 2 J1(w0)/(w0 J0(w0)), w0 = i^{3/2}·womersley_number; accurate also for
// tiny Womersley numbers, where 1 − F_J ≈ i w²/8.
std::complex<double> womersley_one_minus_fj(double womersley_number);

// How big the tree is: n_segments counts every segment of the full tree, n_distinct the (α-steps,
// β-steps) pairs actually evaluated by the memoised recursion per frequency.
struct StructuredTreeSize {
  double n_segments = 0.0;  // may exceed the range of an integer for small r_min
  int n_distinct = 0;
  int max_alpha_steps = 0;  // deepest path through larger daughters only
  int max_beta_steps = 0;   // deepest path through smaller daughters only
};
StructuredTreeSize structured_tree_size(const StructuredTreeParameters& p);

// The impulse response of any impedance given at ω_k = 2πk/T, k = 0..n_samples/2 (z_k.size() must be
// n_samples/2 + 1): z_j = (1/T)·Σ_{k=−N/2}^{N/2} Z(ω_k) e^{2πi jk/N} with Z(−ω) = conj Z(ω); for even N
// the Nyquist term enters as Re Z(ω_{N/2}), the mean of its ±ω images. Then Δt·Σ_j z_j = Z(0) and a
// periodic flow cos(ω_k t) gives p = Re(Z(ω_k) e^{iω_k t}) exactly for k < N/2.
std::vector<double> impulse_response_from_spectrum(const std::vector<std::complex<double>>& z_k,
                                                   double period_s, int n_samples);

}  // namespace hepaflow::solver
