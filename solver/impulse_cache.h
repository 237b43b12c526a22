// Structured-tree impulse responses shared between runs whose trees are the same. Building them is
// most of a run's set-up (solver/structured_tree.h), and the runs of a sensitivity ensemble or of a
// calibration whose free parameters are not the trees' (a vessel wall's stiffness, an RCR) build the
// same ones again and again. A response is keyed by everything it is computed from (the tree's
// parameters, which include the blood's and the period, the steps per period and the impedance
// harmonics), so a cached response is the computed one, bit for bit. Thread-safe; it keeps the
// `capacity` responses added last (a fit that moves the trees' parameters only adds new ones).
#pragma once

#include <cstddef>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "solver/structured_tree.h"

namespace hepaflow::solver {

class ImpulseResponseCache {
 public:
  explicit ImpulseResponseCache(std::size_t capacity = 512) : capacity_(capacity) {}

  // The impulse response of `tree` (structured_tree_impulse_response), computed on first use.
  std::shared_ptr<const std::vector<double>> response(const StructuredTreeParameters& tree,
                                                      int n_steps_per_period, int impedance_harmonics);
  std::size_t hits() const;
  std::size_t size() const;

 private:
  std::size_t capacity_;
  mutable std::mutex mutex_;
  std::map<std::string, std::shared_ptr<const std::vector<double>>> responses_;
  std::deque<std::string> order_;  // keys, oldest first
  std::size_t hits_ = 0;
};

}  // namespace hepaflow::solver
