// `hepaflow impedance`: the input impedance of one structured tree at the harmonics of the cardiac
// frequency, and on request its impulse response, so that users can look at the outlet condition
// the solver will use (and check it against their own code).
#pragma once

#include <CLI/CLI.hpp>
#include <filesystem>

#include "solver/structured_tree.h"

namespace hepaflow::solver {

struct ImpedanceOptions {
  // The tree; its defaults are the paper's (tables 2 and 3), as in a parameter file.
  StructuredTreeParameters tree;
  int harmonics = 64;                      // Z is printed at ω_k = 2πk/T for k = 0..harmonics
  std::filesystem::path impulse_response;  // if set, the impulse response is written there (CSV)
  int samples = 1024;                      // samples per period of the impulse response
  std::filesystem::path output;            // the impedance CSV; standard output when empty
  // The work a request may ask for, checked before any: tree-segment evaluations (frequencies times
  // the tree's distinct segments). 1e8 is about a minute; a mistyped --harmonics 1e9 would be days.
  double max_evaluations = 1e8;

  // The tree's own flags carry the parameter file's [outlet] keys, the others those of [blood] and
  // [flow], so that a value can be copied between the two.
  template <class Fields>
  void fields(Fields& f) {
    f("root_radius_cm", tree.root_radius_cm,
      "root radius of the structured tree, cm (in solve: the terminal's outlet radius)");
    tree.fields(f);
    f("density_g_per_cm3", tree.density_g_per_cm3, "blood density rho, g/cm^3");
    f("viscosity_g_per_cm_s", tree.viscosity_g_per_cm_s, "blood dynamic viscosity mu, g/(cm s)");
    f("period_s", tree.period_s, "cardiac period T, s");
    f("harmonics", harmonics, "print Z at omega_k = 2*pi*k/T for k = 0..harmonics");
    f("impulse_response", impulse_response,
      "write the impulse response z(t) over one period to this CSV file");
    f("samples", samples, "samples per period of the impulse response");
    f("output", output, "write the impedance CSV to this file instead of standard output");
    f("max_evaluations", max_evaluations,
      "refuse a request of more tree-segment evaluations (frequencies x distinct segments) than this");
  }

  void check() const;  // throws hepaflow::Error on a bad value
};

// The driver: computes Z(ω_k) (and z(t)) and writes them; files are written atomically (pipeline/csv.h).
void run_impedance(const ImpedanceOptions& options);

void setup_impedance_command(CLI::App& app);

}  // namespace hepaflow::solver
