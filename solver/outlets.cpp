#include "solver/outlets.h"

#include <numeric>

#include "pipeline/error.h"

namespace hepaflow::solver {

StructuredTreeParameters structured_tree_of(const OutletParameters& p, const SolverParameters& all,
                                            double r_out_cm) {
  StructuredTreeParameters tree = p.tree;
  tree.root_radius_cm = r_out_cm;
  tree.density_g_per_cm3 = all.blood.density_g_per_cm3;
  tree.viscosity_g_per_cm_s = all.blood.viscosity_g_per_cm_s;
  tree.period_s = all.flow.period_s;
  return tree;
}

double outlet_steady_resistance(const OutletParameters& p, const SolverParameters& all, double r_out_cm) {
  switch (p.kind) {
    case OutletKind::kResistance:
      return p.resistance_dyn_s_per_cm5;
    case OutletKind::kRcr:
      return p.r1_dyn_s_per_cm5 + p.r2_dyn_s_per_cm5;
    case OutletKind::kStructuredTree: {
      const StructuredTreeParameters tree = structured_tree_of(p, all, r_out_cm);
      tree.check();
      return structured_tree_impedance(tree, {0.0}).front().real();
    }
  }
  return 0.0;
}

double outlet_reference_pressure(const OutletParameters& p, const SolverParameters& all) {
  if (p.kind == OutletKind::kStructuredTree)
    return (p.p_ref_mmHg ? *p.p_ref_mmHg : all.wall.p0_mmHg) * kDynPerCm2PerMmHg;
  return p.p_venous_mmHg * kDynPerCm2PerMmHg;
}

OutletMemory outlet_memory(const OutletParameters& p, const SolverParameters& all, double r_out_cm,
                           int n_steps_per_period, bool naive_convolution) {
  OutletMemory memory;
  memory.held_bytes = sizeof(Outlet);
  if (p.kind != OutletKind::kStructuredTree) return memory;
  const auto n_samples = static_cast<std::size_t>(n_steps_per_period);
  // z_, kept for reset(), and the convolution; the convolution's own copy of z lives only while it
  // is made, after the impulse response's temporaries are gone.
  memory.held_bytes +=
      8.0 * static_cast<double>(n_samples) + convolution_memory_bytes(n_samples, naive_convolution);
  memory.setup_bytes = impulse_response_setup_bytes(structured_tree_of(p, all, r_out_cm), n_steps_per_period);
  return memory;
}

Outlet::Outlet(const OutletParameters& p, const SolverParameters& all, double r_out_cm, double dt_s,
               int n_steps_per_period, double q_initial, bool naive_convolution,
               ImpulseResponseCache* impulse_cache)
    : kind_(p.kind), dt_(dt_s) {
  switch (kind_) {
    case OutletKind::kResistance:
      p_ref_ = outlet_reference_pressure(p, all);
      r_ = p.resistance_dyn_s_per_cm5;
      steady_resistance_ = r_;
      break;
    case OutletKind::kRcr:
      p_ref_ = outlet_reference_pressure(p, all);
      r_ = p.r1_dyn_s_per_cm5;
      r2_ = p.r2_dyn_s_per_cm5;
      c_ = p.c_cm5_per_dyn;
      steady_resistance_ = r_ + r2_;
      p_c_ = p_ref_ + r2_ * q_initial;  // the steady state of the capacitor at q_initial
      q_last_ = q_initial;
      break;
    case OutletKind::kStructuredTree: {
      p_ref_ = outlet_reference_pressure(p, all);
      const StructuredTreeParameters tree = structured_tree_of(p, all, r_out_cm);
      tree.check();
      z_ = impulse_cache
               ? *impulse_cache->response(tree, n_steps_per_period, all.numerics.impedance_harmonics)
               : structured_tree_impulse_response(tree, n_steps_per_period, all.numerics.impedance_harmonics);
      steady_resistance_ = dt_s * std::accumulate(z_.begin(), z_.end(), 0.0);
      naive_ = naive_convolution;
      reset(q_initial);
      break;
    }
  }
}

void Outlet::reset(double q) {
  switch (kind_) {
    case OutletKind::kResistance:
      return;
    case OutletKind::kRcr:
      p_c_ = p_ref_ + r2_ * q;  // the steady state of the capacitor at q
      q_last_ = q;
      return;
    case OutletKind::kStructuredTree:
      convolution_ = naive_ ? make_naive_convolution(z_, dt_, q) : make_fast_convolution(z_, dt_, q);
      return;
  }
}

OutletState Outlet::state() const {
  OutletState s;
  s.kind = kind_;
  s.p_c = p_c_;
  s.q_last = q_last_;
  if (kind_ == OutletKind::kStructuredTree) s.past_flows = convolution_->past_flows();
  return s;
}

void Outlet::restore(const OutletState& s) {
  if (s.kind != kind_) throw InternalError("an outlet state of another kind of outlet");
  p_c_ = s.p_c;
  q_last_ = s.q_last;
  if (kind_ == OutletKind::kStructuredTree) {
    convolution_ =
        naive_ ? make_naive_convolution(z_, dt_, s.past_flows) : make_fast_convolution(z_, dt_, s.past_flows);
  }
}

void Outlet::affine(double& a, double& b) const {
  switch (kind_) {
    case OutletKind::kResistance:
      a = p_ref_;
      b = r_;
      return;
    case OutletKind::kRcr: {
      const double k = dt_ / (2.0 * r2_ * c_);
      const double base = (p_c_ * (1.0 - k) + (dt_ / c_) * (0.5 * q_last_ + p_ref_ / r2_)) / (1.0 + k);
      a = base;
      b = r_ + (dt_ / c_) * 0.5 / (1.0 + k);
      return;
    }
    case OutletKind::kStructuredTree:
      a = p_ref_ + convolution_->history_pressure();
      b = convolution_->instantaneous_coefficient();
      return;
  }
}

void Outlet::commit(double q) {
  switch (kind_) {
    case OutletKind::kResistance:
      return;
    case OutletKind::kRcr: {
      const double k = dt_ / (2.0 * r2_ * c_);
      p_c_ = (p_c_ * (1.0 - k) + (dt_ / c_) * (0.5 * (q_last_ + q) + p_ref_ / r2_)) / (1.0 + k);
      q_last_ = q;
      return;
    }
    case OutletKind::kStructuredTree:
      convolution_->push(q);
      return;
  }
}

}  // namespace hepaflow::solver
