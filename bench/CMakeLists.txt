# Benchmark programs: one per stage with a speed target (see the issues).

# bench_perfusion: nearest-outlet mapping of 1,000,000 tissue points onto 100 outlets (target < 1 s).
if(NOT TARGET benchmark::benchmark)
  find_package(benchmark REQUIRED)
endif()
add_executable(bench_perfusion bench_perfusion.cpp)
target_link_libraries(bench_perfusion PRIVATE hepaflow_perfusion benchmark::benchmark)

# bench_convolution: structured-tree outlet convolution, naive vs partitioned FFT (target >= 30x at
# N = 4096-8192 samples per period), and the cost of building the impulse response.
if(NOT TARGET benchmark::benchmark)
  find_package(benchmark REQUIRED)
endif()
add_executable(bench_convolution bench_convolution.cpp)
target_link_libraries(bench_convolution PRIVATE hepaflow_structured_tree benchmark::benchmark)

# bench_import: a binary STL soup of 20·4^n triangles (n = 5, 7: 20k and 330k) imported, merged,
# checked and oriented.
if(NOT TARGET benchmark::benchmark)
  find_package(benchmark REQUIRED)
endif()
add_executable(bench_import bench_import.cpp)
target_link_libraries(bench_import PRIVATE hepaflow_surface benchmark::benchmark)

# bench_segment: threshold, islanding, hole filling and surface extraction on a 512x512x300 volume
# (target < 10 s and < 2 GB peak memory, issue 4).
add_executable(bench_segment bench_segment.cpp)
target_link_libraries(bench_segment PRIVATE hepaflow_segmentation)

# bench_solver: the 1D solver on a 9-vessel network with 5 structured-tree outlets (8 periods, fast and
# naive convolution) and on the phantom's two networks to periodicity (target: both under 5 s on one core).
add_executable(bench_solver bench_solver.cpp)
target_link_libraries(bench_solver PRIVATE hepaflow_solver hepaflow_phantom)

# bench_centerlines: Voronoi centerlines of the marching-cubes surface of a phantom vessel tree
# (~500,000 triangles) and of analytic tubes; time split between Delaunay, Voronoi vertices, Voronoi
# graph, endpoints and path search (target < 10 s, issue 5).
add_executable(bench_centerlines bench_centerlines.cpp tree_mask.cpp ../tests/centerlines/test_meshes.cpp)
target_link_libraries(bench_centerlines PRIVATE hepaflow_centerlines hepaflow_phantom hepaflow_segmentation
  VTK::FiltersCore VTK::CommonDataModel)

# bench_graph: the graph stage on VMTK-style centerlines of a synthetic binary tree (2048 outlets by
# default) and of the phantom's truth trees; CPU time of tree build, radii, cleaning, junction
# correction and writing (issue 6).
add_executable(bench_graph bench_graph.cpp)
target_link_libraries(bench_graph PRIVATE hepaflow_graph hepaflow_phantom)

# bench_solver_accuracy: the solver's grid, accuracy against speed (issue 13): the 9-vessel case and the
# phantom's two trees on the old 10 points/cm, the default wavelength grid and any other, each against a
# refined reference grid (RMS of p and q at three points of every vessel; CPU time, periods, steps).
add_executable(bench_solver_accuracy bench_solver_accuracy.cpp)
target_link_libraries(bench_solver_accuracy PRIVATE hepaflow_solver hepaflow_phantom)

# compare_openbf_reference: an openBF model (e.g. ADAN56 with openBF's test/adan/ref files, fetched
# outside the repository) imported and solved, against openBF's own results (issue 17, docs/interop.md).
add_executable(compare_openbf_reference compare_openbf_reference.cpp)
target_link_libraries(compare_openbf_reference PRIVATE hepaflow_interop)

# bench_sensitivity: `hepaflow sensitivity` on the 9-vessel case, samples per second on one core and
# the speed-up from 1 to 2 MPI ranks (issue 18); it runs the hepaflow executable.
add_executable(bench_sensitivity bench_sensitivity.cpp)
add_dependencies(bench_sensitivity hepaflow)
