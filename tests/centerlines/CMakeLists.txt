hepaflow_add_test(test_centerlines SOURCES test_centerlines.cpp test_centerlines_file.cpp test_meshes.cpp test_trunk.cpp
  LINKS hepaflow_centerlines hepaflow_surface hepaflow_vtkio VTK::FiltersCore VTK::CommonDataModel
  LABELS centerlines)
# Against the phantom's truth networks: outlets, distance to the true centerline, radii (slow: makes a
# phantom).
if(TARGET hepaflow_phantom)
  hepaflow_add_test(test_centerlines_phantom SOURCES test_centerlines_phantom.cpp truth_tubes.cpp
    LINKS hepaflow_centerlines hepaflow_phantom hepaflow_segmentation hepaflow_network LABELS centerlines)
endif()
