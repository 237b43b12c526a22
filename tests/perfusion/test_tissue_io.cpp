#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <random>

#include "perfusion/terminals.h"
#include "perfusion/tissue_io.h"
#include "perfusion_test_util.h"
#include "pipeline/atomic_file.h"
#include "pipeline/error.h"

namespace hepaflow {
namespace {

void write_binary_ply(const std::filesystem::path& file, const std::vector<Point3>& points) {
  // Doubles, an extra property and a face element, as mesh exporters write them.
  std::ofstream out(file, std::ios::binary);
  out << "ply\nformat binary_little_endian 1.0\ncomment made by the test\nelement vertex " << points.size()
      << "\nproperty double x\nproperty double y\nproperty double z\nproperty uchar label\n"
         "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  for (const Point3& p : points) {
    out.write(reinterpret_cast<const char*>(p.data()), 3 * sizeof(double));
    out.put(static_cast<char>(3));
  }
  const unsigned char n_corners = 3;
  const int corners[3] = {0, 1, 2};
  out.write(reinterpret_cast<const char*>(&n_corners), 1);
  out.write(reinterpret_cast<const char*>(corners), sizeof corners);
}

TEST(TissueIo, ReadsAsciiAndBinaryPlyAndCsv) {
  test::TempDir dir;
  const std::vector<Point3> points = {{1.5, -2.25, 3.0}, {4.0, 5.0, -6.5}, {-7.125, 8.0, 9.75}};
  write_text_atomically(dir.path() / "a.ply",
                        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                        "property float z\nend_header\n1.5 -2.25 3\n4 5 -6.5\n-7.125 8 9.75\n");
  write_binary_ply(dir.path() / "b.ply", points);
  write_text_atomically(dir.path() / "c.csv", "# LPS mm\nx,y,z\n1.5,-2.25,3\n4,5,-6.5\n-7.125,8,9.75\n");
  write_text_atomically(dir.path() / "d.csv", "\"Points:0\",\"Points:1\",\"Points:2\"\n1,2,3\n");
  for (const char* name : {"a.ply", "b.ply", "c.csv"}) {
    SCOPED_TRACE(name);
    // The values are exact in binary floating point, so they must come back exactly.
    EXPECT_EQ(read_tissue_points(dir.path() / name), points);
  }
  // ParaView quotes its CSV headers.
  EXPECT_EQ(read_tissue_points(dir.path() / "d.csv"), (std::vector<Point3>{{1.0, 2.0, 3.0}}));
  write_text_atomically(dir.path() / "e.csv", "a,b,c\n1,2,3\n");
  EXPECT_NE(test::error_of([&] { read_tissue_points(dir.path() / "e.csv"); }).find("no coordinate columns"),
            std::string::npos);
}

TEST(TissueIo, BadTissueFilesAreErrorsNamingTheFile) {
  test::TempDir dir;
  write_text_atomically(dir.path() / "empty.ply",
                        "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
                        "property float z\nend_header\n");
  write_text_atomically(dir.path() / "garbage.ply", "this is not a ply file\n");
  write_text_atomically(dir.path() / "nan.csv", "x,y,z\n1,2,3\n1,nan,3\n");
  write_text_atomically(dir.path() / "tissue.xyz", "1 2 3\n");
  const std::string empty = test::error_of([&] { read_tissue_points(dir.path() / "empty.ply"); });
  EXPECT_NE(empty.find("empty.ply"), std::string::npos);
  EXPECT_NE(empty.find("no points"), std::string::npos);
  EXPECT_NE(
      test::error_of([&] { read_tissue_points(dir.path() / "garbage.ply"); }).find("not a readable PLY"),
      std::string::npos);
  // A NaN coordinate: read_csv refuses the cell, naming its line and column.
  EXPECT_NE(test::error_of([&] { read_tissue_points(dir.path() / "nan.csv"); }).find("line 3, column y"),
            std::string::npos);
  EXPECT_NE(
      test::error_of([&] { read_tissue_points(dir.path() / "tissue.xyz"); }).find("unknown tissue format"),
      std::string::npos);
  EXPECT_NE(test::error_of([&] { read_tissue_points(dir.path() / "missing.ply"); }).find("no such file"),
            std::string::npos);
}

// Issue 16 (found by scripts/bad_input_sweep.sh): a tissue PLY whose body stops before the vertices its
// header declares was read as whole, VTK making up the missing points (a cut-short segment tissue of
// 30447 points came in with all 30447). Binary and ASCII, cut inside the vertices or declaring more
// than they hold, each is refused naming the file and both counts; a legacy VTK tissue the same, and a
// value that is no number (NUL bytes) as such.
TEST(TissueIo, TissueHoldingFewerPointsThanDeclaredIsRefused) {
  test::TempDir dir;
  const std::vector<Point3> points = {{1.5, -2.25, 3.0}, {4.0, 5.0, -6.5}, {-7.125, 8.0, 9.75}, {0, 0, 0}};
  write_binary_ply(dir.path() / "whole.ply", points);
  const std::string whole = read_file_bytes(dir.path() / "whole.ply");
  const std::size_t body = whole.find("end_header\n") + std::strlen("end_header\n");
  constexpr std::size_t kVertexBytes = 3 * sizeof(double) + 1;
  // Two and a half vertices: the body stops inside the third.
  write_text_atomically(dir.path() / "cut.ply", whole.substr(0, body + 2 * kVertexBytes + 5));
  std::string more = whole;
  more.replace(more.find("element vertex 4"), std::strlen("element vertex 4"), "element vertex 9");
  write_text_atomically(dir.path() / "more.ply", more);
  write_text_atomically(dir.path() / "ascii_cut.ply",
                        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                        "property float z\nend_header\n1.5 -2.25 3\n4 5 -6.5\n");
  // NUL bytes written into a value (a damaged copy): no count is short, but the value is no number.
  write_text_atomically(
      dir.path() / "nul.ply",
      std::string("ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                  "property float z\nend_header\n1.5 -2.25 3\n4 5") +
          std::string(8, '\0') + "1 -6.5\n");
  write_text_atomically(dir.path() / "cut.vtk",
                        "# vtk DataFile Version 3.0\ntissue\nASCII\nDATASET POLYDATA\nPOINTS 3 float\n"
                        "1.5 -2.25 3\n4 5 -6.5\n");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"cut.ply", "element vertex: the header declares 4 vertex elements, the file holds 2"},
      {"more.ply", "element vertex: the header declares 9 vertex elements, the file holds 4"},
      {"ascii_cut.ply", "element vertex: the header declares 3 vertex elements, the file holds 2"},
      {"nul.ply", "element vertex 1: value '5????????1' is not a number"},
      {"cut.vtk", "POINTS: the header declares 3 points, the file holds 2"}};
  for (const auto& [name, problem] : cases) {
    SCOPED_TRACE(name);
    const std::string error = test::error_of([&] { read_tissue_points(dir.path() / name); });
    EXPECT_NE(error.find(name), std::string::npos) << error;
    EXPECT_NE(error.find(problem), std::string::npos) << error;
  }
  EXPECT_EQ(read_tissue_points(dir.path() / "whole.ply"), points);
}

TEST(TissueIo, GridSpacingOfVoxelCentresWithHoles) {
  // An anisotropic CT grid with 30% of the voxels missing and an offset origin.
  std::mt19937 random(4);
  std::bernoulli_distribution keep(0.7);
  std::vector<Point3> points;
  for (int i = 0; i < 30; ++i) {
    for (int j = 0; j < 20; ++j) {
      for (int k = 0; k < 10; ++k) {
        if (keep(random)) points.push_back({-120.3 + 0.703125 * i, 80.1 + 0.8 * j, -40.0 + 2.5 * k});
      }
    }
  }
  const auto spacing = grid_spacing_mm(points);
  ASSERT_TRUE(spacing.has_value());
  // The spacing is averaged over all gaps, so it is as exact as the coordinates (1e-9 mm is generous).
  EXPECT_NEAR((*spacing)[0], 0.703125, 1e-9);
  EXPECT_NEAR((*spacing)[1], 0.8, 1e-9);
  EXPECT_NEAR((*spacing)[2], 2.5, 1e-9);

  points.push_back({-120.3 + 0.703125 * 3.4, 80.1, -40.0});  // off the grid
  EXPECT_FALSE(grid_spacing_mm(points).has_value());
  EXPECT_FALSE(grid_spacing_mm({{1.0, 2.0, 3.0}}).has_value());
}

TEST(TissueIo, WrittenPlyAndVtpReadBack) {
  test::TempDir dir;
  const std::vector<Point3> points =
      test::ellipsoid_voxels({5.0, -100.0, 20.0}, {10.0, 8.0, 6.0}, {2.0, 2.0, 2.0});
  std::vector<PointArray> arrays = {{"flow_ml_s", {}, false}, {"territory", {}, true}};
  for (std::size_t i = 0; i < points.size(); ++i) {
    arrays[0].values.push_back(0.001 * static_cast<double>(i));
    arrays[1].values.push_back(static_cast<double>(i % 17));
  }
  write_tissue_ply(dir.path() / "t.ply", points, arrays, {"positions LPS mm"});
  write_tissue_vtp(dir.path() / "t.vtp", points, arrays, {{"voxel_volume_mm3", 8.0}});

  // The PLY is read back by VTK's reader, not by the code that wrote it. Coordinates are stored as
  // floats: relative rounding 6e-8 of ~100 mm.
  const std::vector<Point3> from_ply = read_tissue_points(dir.path() / "t.ply");
  ASSERT_EQ(from_ply.size(), points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (int axis = 0; axis < 3; ++axis) ASSERT_NEAR(from_ply[i][axis], points[i][axis], 1e-5);
  }
  const std::string ply = read_file_bytes(dir.path() / "t.ply");
  EXPECT_NE(ply.find("property float flow_ml_s\nproperty int territory\n"), std::string::npos);
  EXPECT_NE(ply.find("comment positions LPS mm\n"), std::string::npos);

  const TissueValues values = read_tissue_vtp(dir.path() / "t.vtp", {"territory", "flow_ml_s"});
  ASSERT_EQ(values.points.size(), points.size());
  EXPECT_TRUE(values.arrays[0].integer);
  EXPECT_FALSE(values.arrays[1].integer);
  for (std::size_t i = 0; i < points.size(); ++i) {
    ASSERT_EQ(values.arrays[0].values[i], arrays[1].values[i]);
    // float storage: 6e-8 relative of values below 1.
    ASSERT_NEAR(values.arrays[1].values[i], arrays[0].values[i], 1e-7);
  }
  EXPECT_NE(test::error_of([&] {
              read_tissue_vtp(dir.path() / "t.vtp", {"pressure_mmHg"});
            }).find("no such point array"),
            std::string::npos);
}

TEST(Terminals, ReadsTheSolverFormat) {
  test::TempDir dir;
  const auto file = dir.path() / "portal" / "terminals.csv";
  write_text_atomically(file,
                        "# positions LPS mm, flow mL/s, pressure mmHg\n"
                        "vessel_id,x_mm,y_mm,z_mm,q_mean_ml_s,p_mean_mmHg\n"
                        "4,1.5,2,3,0.25,10.5\n9,-1,-2,-3,0.5,11\n");
  const auto [name, path] = parse_named_path(file.string());
  EXPECT_EQ(name, "portal");
  const TerminalSet set = read_terminals(path, name);
  ASSERT_EQ(set.terminals.size(), 2u);
  EXPECT_EQ(set.terminals[1].vessel_id, 9);
  EXPECT_EQ(set.terminals[0].outlet_mm, (Point3{1.5, 2.0, 3.0}));
  EXPECT_EQ(set.terminals[1].q_mean_ml_s, 0.5);
  EXPECT_EQ(set.terminals[0].p_mean_mmHg, 10.5);
  // Round trip through the writer.
  write_terminals(dir.path() / "copy.csv", set);
  EXPECT_EQ(read_terminals(dir.path() / "copy.csv", "x").terminals[1].outlet_mm, (Point3{-1.0, -2.0, -3.0}));
  EXPECT_EQ(parse_named_path("hepatic=some/where.csv").first, "hepatic");
  EXPECT_EQ(parse_named_path("some/hepatic artery.csv").first, "hepatic_artery");
}

TEST(Terminals, MalformedFilesAreErrorsNamingFileAndRow) {
  test::TempDir dir;
  const std::string header = "vessel_id,x_mm,y_mm,z_mm,q_mean_ml_s,p_mean_mmHg\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {header, "no data rows"},
      {"vessel_id,x_mm,y_mm,z_mm,q_mean_ml_s\n1,0,0,0,1\n", "no column 'p_mean_mmHg'"},
      {header + "1,0,0,0,1,abc\n", "not a number"},
      {header + "1,0,0,0,1\n", "has 5 fields"},
      {header + "1.5,0,0,0,1,2\n", "non-negative integer"},
      {header + "1,0,0,0,1,2\n1,1,1,1,1,2\n", "data row 2: vessel 1 appears twice"},
      {header + "1,0,inf,0,1,2\n", "not finite"},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    // Appended piecewise: "t" + std::to_string(i) trips GCC 12's false -Wrestrict at -O3.
    std::string name = "terminals_";
    name += std::to_string(i);
    name += ".csv";
    const auto file = dir.path() / name;
    write_text_atomically(file, cases[i].first);
    const std::string message = test::error_of([&] { read_terminals(file, "portal"); });
    EXPECT_NE(message.find(file.filename().string()), std::string::npos) << message;
    EXPECT_NE(message.find(cases[i].second), std::string::npos) << message;
  }
}

}  // namespace
}  // namespace hepaflow
