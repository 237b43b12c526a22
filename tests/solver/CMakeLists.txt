# Solver tests.
# --- structured tree ---
hepaflow_add_test(test_structured_tree SOURCES test_structured_tree.cpp LINKS hepaflow_structured_tree
                  hepaflow_solver LABELS solver)
hepaflow_add_test(test_outlet_convolution SOURCES test_outlet_convolution.cpp LINKS hepaflow_structured_tree
                  LABELS solver)

# --- time-domain solver ---
hepaflow_add_test(test_parameter_writer SOURCES test_parameter_writer.cpp LINKS hepaflow_solver LABELS solver)
hepaflow_add_test(test_solver_verification SOURCES test_solver_verification.cpp LINKS hepaflow_solver LABELS solver)
hepaflow_add_test(test_solver_networks SOURCES test_solver_networks.cpp LINKS hepaflow_solver LABELS solver)
hepaflow_add_test(test_solver_phantom SOURCES test_solver_phantom.cpp LINKS hepaflow_solver hepaflow_phantom
                  LABELS solver)
hepaflow_add_test(test_solver_grid SOURCES test_solver_grid.cpp LINKS hepaflow_solver LABELS solver)
hepaflow_add_test(test_solver_mass_balance SOURCES test_solver_mass_balance.cpp LINKS hepaflow_solver
                  LABELS solver)
hepaflow_add_test(test_pvd_series SOURCES test_pvd_series.cpp LINKS hepaflow_solver VTK::IOXMLParser LABELS solver)
hepaflow_add_test(test_solver_warm_start SOURCES test_solver_warm_start.cpp LINKS hepaflow_solver LABELS solver)
