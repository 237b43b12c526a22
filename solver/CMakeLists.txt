# The solver stage (docs/stages.md "solve" and "impedance"; file formats in docs/formats.md).

# --- structured tree ---
# Olufsen's structured-tree outlet impedance, its impulse response and the outlet convolution
# (naive reference and partitioned FFT form) and complex Bessel functions.
hepaflow_add_library(hepaflow_structured_tree
  SOURCES bessel.cpp structured_tree.cpp outlet_convolution.cpp
  LINKS hepaflow_core PkgConfig::FFTW3)

# --- time-domain solver ---
# The 1D network solver (Lax–Wendroff, junctions, inflow, RCR/resistance/structured-tree outlets, WSS),
# its parameter file (reader and writer), result writers, `hepaflow solve` and `hepaflow impedance` (one
# structured tree, its flags held to the parameter file's bounds).
hepaflow_add_library(hepaflow_solver
  SOURCES parameters.cpp parameter_writer.cpp inflow.cpp lax_wendroff.cpp boundary.cpp junction.cpp outlets.cpp
          impulse_cache.cpp
          simulation.cpp results.cpp results_vtp.cpp pvd_series.cpp olufsen_format.cpp solve.cpp command.cpp
          impedance_command.cpp
  LINKS hepaflow_structured_tree hepaflow_network hepaflow_plot hepaflow_vtkio hepaflow_core OpenMP::OpenMP_CXX)
