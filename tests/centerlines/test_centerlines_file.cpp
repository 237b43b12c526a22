// The stage from files: an STL surface in, a VTP of centerlines out that VMTK and 3D Slicer read.
#include <gtest/gtest.h>
#include <unistd.h>
#include <vtkCellData.h>
#include <vtkDataArray.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "centerlines/centerlines.h"
#include "pipeline/error.h"
#include "pipeline/progress.h"
#include "pipeline/vtk_files.h"
#include "test_meshes.h"

namespace hepaflow {
namespace {

TEST(CenterlinesFile, StlToVtpWithRadiiAndManifest) {
  Progress::set_quiet(true);
  const std::filesystem::path folder =
      std::filesystem::temp_directory_path() / "hepaflow_test_centerlines_file";
  std::filesystem::remove_all(folder);
  std::filesystem::create_directories(folder);
  // An open straight tube of radius 1.5 mm along x, off the origin, checks the file contract.
  test::TubeSpec spec;
  spec.axis = [](double t) { return test::Vec3{20.0 * t, 5.0, -3.0}; };
  spec.radius = [](double) { return 1.5; };
  spec.n_rings = 120;
  spec.n_around = 48;
  write_stl(folder / "vessel.stl", test::make_tube(spec));

  CenterlineOptions options;
  options.step_mm = 0.25;
  run_centerlines(folder / "vessel.stl", folder / "vessel.vtp", options, ImportOptions{});

  const auto polydata = read_polydata(folder / "vessel.vtp");
  EXPECT_EQ(field_data_string(polydata, "SPACE"), "LPS");
  EXPECT_EQ(field_data_string(polydata, "LengthUnit"), "mm");
  ASSERT_EQ(polydata->GetNumberOfLines(), 1);
  vtkDataArray* radius = polydata->GetPointData()->GetArray("MaximumInscribedSphereRadius");
  ASSERT_NE(radius, nullptr);
  ASSERT_NE(polydata->GetCellData()->GetArray("CenterlineIds"), nullptr);
  ASSERT_NE(polydata->GetCellData()->GetArray("OutletIndex"), nullptr);
  // 20 mm at steps of at most 0.25 mm: at least 81 points.
  EXPECT_GE(polydata->GetNumberOfPoints(), 81);
  // Away from the openings (one radius, see the analytic tests) the radius is the tube's within the
  // specification's 5%, and the points lie on the axis y = 5, z = −3 within 5% of the radius.
  for (vtkIdType p = 0; p < polydata->GetNumberOfPoints(); ++p) {
    double x[3];
    polydata->GetPoint(p, x);
    if (x[0] < 1.5 || x[0] > 18.5) continue;
    EXPECT_NEAR(radius->GetTuple1(p), 1.5, 0.05 * 1.5) << "point " << p;
    EXPECT_LT(std::hypot(x[1] - 5.0, x[2] + 3.0), 0.05 * 1.5) << "point " << p;
  }
  EXPECT_TRUE(std::filesystem::exists(folder / "manifest.json"));
  std::filesystem::remove_all(folder);
}

TEST(CenterlinesFile, ASurfaceOfTheWrongScaleIsRefusedBeforeAnyWork) {
  // The tube scaled by 1e30 (coordinates a float barely holds: it crashed the Delaunay step) and by
  // 1e6 (a file in nm read as mm: 18 GB and still running after 2 minutes). Both are refused when
  // read, naming the file and the vertex or the extent; the same tube in metres read with --units m
  // would be fine.
  Progress::set_quiet(true);
  const std::filesystem::path folder = std::filesystem::temp_directory_path() /
                                       ("hepaflow_test_centerlines_scale_" + std::to_string(::getpid()));
  std::filesystem::remove_all(folder);
  std::filesystem::create_directories(folder);
  test::TubeSpec spec;
  spec.axis = [](double t) { return test::Vec3{20.0 * t, 5.0, -3.0}; };
  spec.radius = [](double) { return 1.5; };
  const TriangleMesh tube = test::make_tube(spec);
  for (const double scale : {1e30, 1e6}) {
    TriangleMesh scaled = tube;
    for (auto& v : scaled.vertices_mm)
      for (double& x : v) x *= scale;
    const std::filesystem::path file = folder / "scaled.stl";
    write_stl(file, scaled);
    try {
      run_centerlines(file, folder / "scaled.vtp", CenterlineOptions{}, ImportOptions{});
      ADD_FAILURE() << "a tube scaled by " << scale << " was accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.file(), file);
      EXPECT_NE(e.problem().find("not a vessel surface in mm"), std::string::npos) << e.what();
    }
  }
  std::filesystem::remove_all(folder);
}

}  // namespace
}  // namespace hepaflow
