# The pipeline driver (`hepaflow run`): the case file, the stage table, the scheduler and one task
# builder per stage. It sits above every stage library and below the commands; nothing under it
# knows it exists.
hepaflow_add_library(hepaflow_driver
  SOURCES stages.cpp case_file.cpp task_runner.cpp run.cpp report.cpp run_command.cpp
          tasks_segment.cpp tasks_centerlines.cpp tasks_graph.cpp tasks_calibrate.cpp tasks_solve.cpp tasks_perfuse.cpp
  LINKS hepaflow_core hepaflow_plot hepaflow_segmentation hepaflow_surface hepaflow_centerlines
        hepaflow_graph hepaflow_solver hepaflow_perfusion hepaflow_inference TBB::tbb)
