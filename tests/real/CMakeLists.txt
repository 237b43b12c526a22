# Tests on the real vessel data of the project's shared folder (../shared/data/real beside the
# repository, or HEPAFLOW_REAL_DATA): skipped, saying so, where the data is not there.
hepaflow_add_test(test_real_data SOURCES test_real_data.cpp
                  LINKS hepaflow_segmentation hepaflow_surface hepaflow_centerlines hepaflow_graph hepaflow_solver
                        hepaflow_perfusion VTK::IOXML VTK::CommonDataModel
                  LABELS real)
