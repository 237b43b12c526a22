configure_file(version.h.in ${PROJECT_BINARY_DIR}/pipeline/version.h @ONLY)

hepaflow_add_library(hepaflow_core
  SOURCES error.cpp atomic_file.cpp progress.cpp options.cpp csv.cpp manifest.cpp command.cpp declared_counts.cpp
  LINKS nlohmann_json::nlohmann_json toml11::toml11 CLI11::CLI11 OpenSSL::Crypto)

# VTK file helpers, kept apart so that stages without VTK do not pull it in.
hepaflow_add_library(hepaflow_vtkio
  SOURCES vtk_files.cpp
  LINKS hepaflow_core VTK::CommonCore VTK::CommonMisc VTK::CommonDataModel VTK::IOXML VTK::IOLegacy)

# PNG line plots (waveforms) with OpenCV, for the solver, the report and other stages.
hepaflow_add_library(hepaflow_plot
  SOURCES plot.cpp
  LINKS hepaflow_core opencv_core opencv_imgproc opencv_imgcodecs)
