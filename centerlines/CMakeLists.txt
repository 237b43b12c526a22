# The centerlines stage: see DESIGN.md. CGAL is confined to voronoi.cpp, VTK to centerlines_io.cpp.
hepaflow_add_library(hepaflow_centerlines
  SOURCES voronoi.cpp paths.cpp endpoints.cpp flat_caps.cpp resample.cpp trunk.cpp centerlines.cpp centerlines_io.cpp
          command.cpp
  LINKS hepaflow_core hepaflow_vtkio hepaflow_network hepaflow_surface CGAL::CGAL)
