# Tests of the segmentation stage (segment and import).

# import: surfaces from files
hepaflow_add_test(test_import SOURCES test_import.cpp LINKS hepaflow_surface VTK::IOLegacy LABELS segmentation)

# segment: volumes to masks and surfaces
find_package(ZLIB REQUIRED)  # tests write gzip streams (.nii.gz, a gzip-encoded .seg.nrrd as Slicer writes)
hepaflow_add_test(test_segment SOURCES test_segment.cpp
  LINKS hepaflow_segmentation VTK::IOPLY VTK::CommonDataModel opencv_core opencv_imgcodecs LABELS segmentation)
hepaflow_add_test(test_segment_io SOURCES test_segment_io.cpp
  LINKS hepaflow_segmentation ${ITK_LIBRARIES} ZLIB::ZLIB LABELS segmentation)
if(TARGET hepaflow_phantom)
  hepaflow_add_test(test_segment_phantom SOURCES test_segment_phantom.cpp
    LINKS hepaflow_segmentation hepaflow_phantom LABELS segmentation)
endif()

# 3D Slicer segmentations (.seg.nrrd) as segment inputs, structures chosen by segment name
hepaflow_add_test(test_slicer_segmentation SOURCES test_slicer_segmentation.cpp
  LINKS hepaflow_segmentation ZLIB::ZLIB LABELS segmentation)
