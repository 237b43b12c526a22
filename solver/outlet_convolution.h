// The structured-tree outlet condition in the time domain: p(t) = ∫_{t−T}^{t} z(t − τ) q(τ) dτ,
// discretised as p_n = Δt·Σ_{j=0}^{N−1} z_j q_{n−j} with q periodic history (Olufsen 2000). The
// impulse response z comes from solver/structured_tree.h; solver/outlets.h applies the result.
//
// At time step n the solver knows all q_{n−j}, j ≥ 1, and solves for q_n together with the outlet's
// characteristic; so the convolution is split into the known history part and Δt·z_0·q_n.
#pragma once

#include <memory>
#include <vector>

namespace hepaflow::solver {

class OutletConvolution {
 public:
  virtual ~OutletConvolution() = default;
  // Δt·Σ_{j=1}^{N−1} z_j q_{n−j}: the pressure contribution of past flows at the coming step n.
  virtual double history_pressure() const = 0;
  // Δt·z_0: the coefficient of the unknown q_n.
  virtual double instantaneous_coefficient() const = 0;
  // Appends q_n once step n is solved; the history moves one step.
  virtual void push(double q_n) = 0;
  // The N−1 past flows q_{n−N+1}, …, q_{n−1} (oldest first) that the coming step's history sums: the
  // whole state of the convolution, so that a run can continue from it (solver/simulation.h, warm start).
  virtual std::vector<double> past_flows() const = 0;
};

// `z` are the N impulse-response samples, `dt_s` the time step (N·dt = T), `q_initial` the flow
// assumed for all past steps. The naive form sums the N terms afresh at every step, as the reference
// C code does, and is kept as the reference for tests and for `solve --naive-convolution`; the fast
// form gives the same numbers (to rounding) at a cost per step that grows like sqrt(N) instead of N.
std::unique_ptr<OutletConvolution> make_naive_convolution(std::vector<double> z, double dt_s,
                                                          double q_initial);
std::unique_ptr<OutletConvolution> make_fast_convolution(std::vector<double> z, double dt_s,
                                                         double q_initial);

// The fast form with a chosen block size. It is a uniformly partitioned overlap-save convolution
// (blocks of `block_size` samples, FFTs of 2·block_size): at each block boundary one FFT of the
// block just completed, a frequency-domain multiply-accumulate over the ⌈N/B⌉ kernel partitions and
// one inverse FFT give the contribution of all completed blocks to the next B steps; the few samples
// of the current block are summed directly, so there is no latency and the result is exact up to
// rounding. Cost per step ≈ B/2 real multiply-adds (direct part) + N/B complex multiply-adds (delay
// line) + two FFTs of 2B per B steps. block_size = 0 picks the smallest power of two ≥ sqrt(8N),
// which balances the first two; otherwise it must be a power of two ≥ 2.
std::unique_ptr<OutletConvolution> make_fast_convolution(std::vector<double> z, double dt_s, double q_initial,
                                                         int block_size);

// Both forms continuing from a history: `past_flows` as past_flows() gives it (N−1 flows, oldest
// first). A constant history q is the same as q_initial = q.
std::unique_ptr<OutletConvolution> make_naive_convolution(std::vector<double> z, double dt_s,
                                                          std::vector<double> past_flows);
std::unique_ptr<OutletConvolution> make_fast_convolution(std::vector<double> z, double dt_s,
                                                         std::vector<double> past_flows, int block_size = 0);

// The bytes a convolution of an N-sample impulse response made by the functions above holds (the
// fast form at its default block size): its buffers, its history of N−1 flows, and for the fast form
// its two FFTW plans. For the memory estimate a run makes before it allocates (solver/simulation.h).
double convolution_memory_bytes(std::size_t n_samples, bool naive);

}  // namespace hepaflow::solver
