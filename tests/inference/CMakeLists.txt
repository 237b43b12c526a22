# Inference tests (parameter keys, quantities, calibration, sensitivity, MPI).
hepaflow_add_test(test_parameter_keys SOURCES test_parameter_keys.cpp LINKS hepaflow_inference LABELS inference)
hepaflow_add_test(test_calibrate SOURCES test_calibrate.cpp LINKS hepaflow_inference LABELS inference)
# The Ishigami analysis as a program of its own, which the MPI test starts under `mpirun -n 2`.
if(HEPAFLOW_BUILD_TESTS)
  add_executable(ishigami_sensitivity ishigami_sensitivity.cpp)
  target_link_libraries(ishigami_sensitivity PRIVATE hepaflow_inference)
endif()
hepaflow_add_test(test_sensitivity SOURCES test_sensitivity.cpp LINKS hepaflow_inference LABELS inference)
if(HEPAFLOW_BUILD_TESTS)
  target_compile_definitions(test_sensitivity PRIVATE ISHIGAMI_EXE="$<TARGET_FILE:ishigami_sensitivity>")
  add_dependencies(test_sensitivity ishigami_sensitivity)
endif()
hepaflow_add_test(test_sensitivity_phantom SOURCES test_sensitivity_phantom.cpp
                  LINKS hepaflow_inference hepaflow_phantom LABELS inference phantom)
