// Surface import: every format round-trips a known closed mesh; frames, units, orientation,
// de-duplication, degenerate faces, holes and non-manifold input are handled as documented. Test
// meshes (an icosphere, cubes) are built here and written by this file's own writers.
#include <gtest/gtest.h>
#include <unistd.h>
#include <vtkDoubleArray.h>
#include <vtkFieldData.h>
#include <vtkIntArray.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkPolyDataWriter.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include "pipeline/atomic_file.h"
#include "pipeline/error.h"
#include "pipeline/progress.h"
#include "segmentation/import_command.h"
#include "segmentation/mesh_polydata.h"
#include "segmentation/surface.h"
#include "tests/segmentation/icosphere.h"

namespace hepaflow {
namespace {

using Vec3 = std::array<double, 3>;

const bool kQuiet = [] {
  Progress::set_quiet(true);
  return true;
}();

class TempDir {
 public:
  TempDir()
      : path_(std::filesystem::temp_directory_path() /
              ("hepaflow-import-" + std::to_string(::getpid()) + "-" +
               ::testing::UnitTest::GetInstance()->current_test_info()->name())) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// --- test geometry --------------------------------------------------------------------------------

// An axis-aligned box from `lo` to `hi` as 12 outward-oriented triangles on 8 vertices.
TriangleMesh box(const Vec3& lo, const Vec3& hi) {
  TriangleMesh mesh;
  for (int i = 0; i < 8; ++i) {
    mesh.vertices_mm.push_back({(i & 1) ? hi[0] : lo[0], (i & 2) ? hi[1] : lo[1], (i & 4) ? hi[2] : lo[2]});
  }
  // Quads listed counter-clockwise seen from outside.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    mesh.triangles.push_back({q[0], q[1], q[2]});
    mesh.triangles.push_back({q[0], q[2], q[3]});
  }
  return mesh;
}

TriangleMesh append(TriangleMesh a, const TriangleMesh& b) {
  const int offset = static_cast<int>(a.vertices_mm.size());
  a.vertices_mm.insert(a.vertices_mm.end(), b.vertices_mm.begin(), b.vertices_mm.end());
  for (const auto& t : b.triangles) a.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  return a;
}

// --- independent measures -------------------------------------------------------------------------

// Divergence theorem, written out here so the test does not depend on the code's own volume.
double volume_of(const TriangleMesh& mesh) {
  double volume = 0.0;
  for (const auto& t : mesh.triangles) {
    const Vec3& a = mesh.vertices_mm[static_cast<std::size_t>(t[0])];
    const Vec3& b = mesh.vertices_mm[static_cast<std::size_t>(t[1])];
    const Vec3& c = mesh.vertices_mm[static_cast<std::size_t>(t[2])];
    volume += a[0] * (b[1] * c[2] - b[2] * c[1]) + a[1] * (b[2] * c[0] - b[0] * c[2]) +
              a[2] * (b[0] * c[1] - b[1] * c[0]);
  }
  return volume / 6.0;
}

double max_abs_coordinate(const TriangleMesh& mesh) {
  double m = 0.0;
  for (const Vec3& p : mesh.vertices_mm) {
    for (double x : p) m = std::max(m, std::abs(x));
  }
  return m;
}

struct Topology {
  std::size_t n_edges = 0;
  std::size_t n_boundary_edges = 0;     // in one face
  std::size_t n_nonmanifold_edges = 0;  // in more than two faces
  std::size_t n_repeated_directed = 0;  // a directed edge used twice: inconsistent orientation
};

Topology topology_of(const TriangleMesh& mesh) {
  std::map<std::pair<int, int>, int> undirected;
  std::map<std::pair<int, int>, int> directed;
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      const int a = t[k];
      const int b = t[(k + 1) % 3];
      ++undirected[std::minmax(a, b)];
      ++directed[{a, b}];
    }
  }
  Topology topology;
  topology.n_edges = undirected.size();
  for (const auto& [edge, count] : undirected) {
    if (count == 1) ++topology.n_boundary_edges;
    if (count > 2) ++topology.n_nonmanifold_edges;
  }
  for (const auto& [edge, count] : directed) {
    if (count > 1) ++topology.n_repeated_directed;
  }
  return topology;
}

long euler_characteristic(const TriangleMesh& mesh) {
  return static_cast<long>(mesh.vertices_mm.size()) - static_cast<long>(topology_of(mesh).n_edges) +
         static_cast<long>(mesh.triangles.size());
}

// A closed, consistently oriented 2-manifold: every edge in exactly two faces, used once each way.
void expect_closed_and_consistent(const TriangleMesh& mesh) {
  const Topology topology = topology_of(mesh);
  EXPECT_EQ(topology.n_boundary_edges, 0U);
  EXPECT_EQ(topology.n_nonmanifold_edges, 0U);
  EXPECT_EQ(topology.n_repeated_directed, 0U);
}

// Every vertex of `actual` lies within `tolerance_mm` of a distinct vertex of `expected`.
void expect_same_vertex_set(const TriangleMesh& actual, const TriangleMesh& expected, double tolerance_mm) {
  ASSERT_EQ(actual.vertices_mm.size(), expected.vertices_mm.size());
  std::vector<bool> used(expected.vertices_mm.size(), false);
  for (const Vec3& p : actual.vertices_mm) {
    double best = 1e300;
    std::size_t best_idx = 0;
    for (std::size_t i = 0; i < expected.vertices_mm.size(); ++i) {
      const Vec3& q = expected.vertices_mm[i];
      const double d = std::hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]);
      if (d < best) {
        best = d;
        best_idx = i;
      }
    }
    ASSERT_LE(best, tolerance_mm) << "vertex (" << p[0] << ", " << p[1] << ", " << p[2] << ") has no partner";
    ASSERT_FALSE(used[best_idx]) << "two vertices matched the same expected vertex";
    used[best_idx] = true;
  }
}

// --- writers (this file's own, so the reader is tested against an independent encoding) -----------

Vec3 facet_normal(const TriangleMesh& mesh, const std::array<int, 3>& t) {
  const Vec3& a = mesh.vertices_mm[static_cast<std::size_t>(t[0])];
  const Vec3& b = mesh.vertices_mm[static_cast<std::size_t>(t[1])];
  const Vec3& c = mesh.vertices_mm[static_cast<std::size_t>(t[2])];
  const Vec3 u{b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const Vec3 w{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  Vec3 n{u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
  const double length = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  for (double& x : n) x = length > 0 ? x / length : 0.0;
  return n;
}

void write_ascii_stl(const std::filesystem::path& file, const TriangleMesh& mesh,
                     const std::string& name = "test") {
  std::ofstream out(file);
  out.precision(17);
  out << "solid " << name << "\n";
  for (const auto& t : mesh.triangles) {
    const Vec3 n = facet_normal(mesh, t);
    out << "  facet normal " << n[0] << " " << n[1] << " " << n[2] << "\n    outer loop\n";
    for (int v : t) {
      const Vec3& p = mesh.vertices_mm[static_cast<std::size_t>(v)];
      out << "      vertex " << p[0] << " " << p[1] << " " << p[2] << "\n";
    }
    out << "    endloop\n  endfacet\n";
  }
  out << "endsolid " << name << "\n";
}

template <class T>
void put(std::ofstream& out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  out.write(bytes, sizeof(T));
}

void write_binary_stl(const std::filesystem::path& file, const TriangleMesh& mesh,
                      const std::string& header = "") {
  std::ofstream out(file, std::ios::binary);
  char head[80] = {};
  std::strncpy(head, header.c_str(), sizeof head - 1);
  out.write(head, sizeof head);
  put(out, static_cast<std::uint32_t>(mesh.triangles.size()));
  for (const auto& t : mesh.triangles) {
    for (double x : facet_normal(mesh, t)) put(out, static_cast<float>(x));
    for (int v : t) {
      for (double x : mesh.vertices_mm[static_cast<std::size_t>(v)]) put(out, static_cast<float>(x));
    }
    put(out, std::uint16_t{0});
  }
}

void write_obj(const std::filesystem::path& file, const TriangleMesh& mesh, const std::string& comment = "") {
  std::ofstream out(file);
  out.precision(17);
  if (!comment.empty()) out << "# " << comment << "\n";
  for (const Vec3& p : mesh.vertices_mm) out << "v " << p[0] << " " << p[1] << " " << p[2] << "\n";
  for (const auto& t : mesh.triangles) out << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
}

void write_ply(const std::filesystem::path& file, const TriangleMesh& mesh, const std::string& comment = "") {
  std::ofstream out(file);
  out.precision(17);
  out << "ply\nformat ascii 1.0\n";
  if (!comment.empty()) out << "comment " << comment << "\n";
  out << "element vertex " << mesh.vertices_mm.size()
      << "\nproperty double x\nproperty double y\nproperty double z\n";
  out << "element face " << mesh.triangles.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const Vec3& p : mesh.vertices_mm) out << p[0] << " " << p[1] << " " << p[2] << "\n";
  for (const auto& t : mesh.triangles) out << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
}

void write_off(const std::filesystem::path& file, const TriangleMesh& mesh) {
  std::ofstream out(file);
  out.precision(17);
  out << "OFF\n" << mesh.vertices_mm.size() << " " << mesh.triangles.size() << " 0\n";
  for (const Vec3& p : mesh.vertices_mm) out << p[0] << " " << p[1] << " " << p[2] << "\n";
  for (const auto& t : mesh.triangles) out << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
}

void write_legacy_vtk(const std::filesystem::path& file, const TriangleMesh& mesh,
                      const std::string& header = "test") {
  std::ofstream out(file);
  out.precision(17);
  out << "# vtk DataFile Version 3.0\n" << header << "\nASCII\nDATASET POLYDATA\n";
  out << "POINTS " << mesh.vertices_mm.size() << " double\n";
  for (const Vec3& p : mesh.vertices_mm) out << p[0] << " " << p[1] << " " << p[2] << "\n";
  out << "POLYGONS " << mesh.triangles.size() << " " << 4 * mesh.triangles.size() << "\n";
  for (const auto& t : mesh.triangles) out << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
}

void write_vtp(const std::filesystem::path& file, const TriangleMesh& mesh, const std::string& space = "") {
  std::ofstream out(file);
  out.precision(17);
  out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
      << "<PolyData>\n";
  if (!space.empty()) {
    // String arrays in ASCII VTK XML are the characters' codes, each string terminated by 0.
    out << "<FieldData><Array type=\"String\" Name=\"SPACE\" NumberOfTuples=\"1\" format=\"ascii\">";
    for (char c : space) out << static_cast<int>(c) << " ";
    out << "0</Array></FieldData>\n";
  }
  out << "<Piece NumberOfPoints=\"" << mesh.vertices_mm.size()
      << "\" NumberOfVerts=\"0\" NumberOfLines=\"0\" "
      << "NumberOfStrips=\"0\" NumberOfPolys=\"" << mesh.triangles.size() << "\">\n";
  out << "<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (const Vec3& p : mesh.vertices_mm) out << p[0] << " " << p[1] << " " << p[2] << "\n";
  out << "</DataArray></Points>\n<Polys><DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (const auto& t : mesh.triangles) out << t[0] << " " << t[1] << " " << t[2] << "\n";
  out << "</DataArray><DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  for (std::size_t i = 1; i <= mesh.triangles.size(); ++i) out << 3 * i << " ";
  out << "\n</DataArray></Polys>\n</Piece>\n</PolyData>\n</VTKFile>\n";
}

// --- shared expectations --------------------------------------------------------------------------

const Vec3 kCentre{-40.0, 25.0, 110.0};  // a CT-like position, away from the origin
constexpr double kRadius = 10.0;

// Files store single-precision floats (binary STL, and assimp reads every format into floats): a
// coordinate is off by at most 2^-24 of its magnitude; 4 ulp leaves room for the reader's rounding.
double float_tolerance_mm(const TriangleMesh& mesh) {
  return 4.0 * std::ldexp(max_abs_coordinate(mesh), -24);
}

// The volume then moves by at most 3·(coordinate error / radius) relatively (it is cubic in the
// coordinates); with |coordinate| ≈ 12 R that is 3·12·6e-8 ≈ 2e-6, and 1e-5 leaves a margin of 5.
constexpr double kFloatVolumeRelTolerance = 1e-5;

void expect_round_trip(const TriangleMesh& imported, const TriangleMesh& original) {
  expect_same_vertex_set(imported, original, float_tolerance_mm(original));
  EXPECT_EQ(imported.triangles.size(), original.triangles.size());
  expect_closed_and_consistent(imported);
  EXPECT_EQ(euler_characteristic(imported), 2);
  const double expected_volume = volume_of(original);
  EXPECT_GT(volume_of(imported), 0.0);
  EXPECT_NEAR(volume_of(imported), expected_volume, kFloatVolumeRelTolerance * expected_volume);
}

// --- tests ----------------------------------------------------------------------------------------

TEST(ImportFormats, EachFormatRoundTripsAnIcosphere) {
  TempDir dir;
  const TriangleMesh sphere = icosphere(kRadius, 3, kCentre);
  ASSERT_GT(volume_of(sphere), 0.0) << "fixture must be outward oriented";
  ASSERT_EQ(sphere.vertices_mm.size(), 642U);
  const std::vector<std::pair<std::string, std::function<void(const std::filesystem::path&)>>> writers = {
      {"ascii.stl", [&](const auto& f) { write_ascii_stl(f, sphere); }},
      {"binary.stl", [&](const auto& f) { write_binary_stl(f, sphere, "binary"); }},
      {"sphere.obj", [&](const auto& f) { write_obj(f, sphere); }},
      {"sphere.ply", [&](const auto& f) { write_ply(f, sphere); }},
      {"sphere.off", [&](const auto& f) { write_off(f, sphere); }},
      {"sphere.vtk", [&](const auto& f) { write_legacy_vtk(f, sphere); }},
      {"sphere.vtp", [&](const auto& f) { write_vtp(f, sphere); }},
  };
  for (const auto& [name, write] : writers) {
    SCOPED_TRACE(name);
    const auto file = dir / name;
    write(file);
    ImportReport report;
    const TriangleMesh imported = import_surfaces({file}, ImportOptions{}, false, &report);
    expect_round_trip(imported, sphere);
    EXPECT_EQ(report.n_holes_filled, 0U);
    EXPECT_EQ(report.n_faces_flipped, 0U);
    EXPECT_EQ(report.n_components, 1U);
    EXPECT_EQ(report.n_self_intersections, 0U);
  }
}

TEST(ImportFormats, ObjQuadsAreTriangulated) {
  TempDir dir;
  const TriangleMesh cube = box({0, 0, 0}, {20, 20, 20});
  const auto file = dir / "cube.obj";
  {
    std::ofstream out(file);
    for (const Vec3& p : cube.vertices_mm) out << "v " << p[0] << " " << p[1] << " " << p[2] << "\n";
    out << "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n";
  }
  const TriangleMesh imported = import_surface(file, ImportOptions{});
  EXPECT_EQ(imported.triangles.size(), 12U);
  expect_same_vertex_set(imported, cube, 0.0);  // small integers are exact in float
  expect_closed_and_consistent(imported);
  EXPECT_DOUBLE_EQ(volume_of(imported), 8000.0);  // 20³; exact integer arithmetic
}

TEST(ImportFormats, LegacyVtkTriangleStripsAreRead) {
  TempDir dir;
  const TriangleMesh cube = box({1, 2, 3}, {11, 12, 13});
  const auto file = dir / "strips.vtk";
  {
    // Two faces as polygons (quads), four as triangle strips [a, b, d, c] of quads a b c d.
    std::ofstream out(file);
    out << "# vtk DataFile Version 3.0\nstrips\nASCII\nDATASET POLYDATA\nPOINTS 8 double\n";
    for (const Vec3& p : cube.vertices_mm) out << p[0] << " " << p[1] << " " << p[2] << "\n";
    out << "POLYGONS 2 10\n4 0 2 3 1\n4 4 5 7 6\n";
    out << "TRIANGLE_STRIPS 4 20\n4 0 1 4 5\n4 2 6 3 7\n4 0 4 2 6\n4 1 3 5 7\n";
  }
  ImportReport report;
  const TriangleMesh imported = import_surfaces({file}, ImportOptions{}, false, &report);
  EXPECT_EQ(imported.triangles.size(), 12U);
  expect_same_vertex_set(imported, cube, 0.0);
  expect_closed_and_consistent(imported);
  EXPECT_NEAR(volume_of(imported), 1000.0, 1e-9);  // 10³; rounding of sums of small integers only
}

TEST(ImportFormats, StlSoupIsMergedIntoSharedVertices) {
  TempDir dir;
  const TriangleMesh sphere = icosphere(kRadius, 2, kCentre);
  const auto file = dir / "soup.stl";
  write_binary_stl(file, sphere);
  ImportReport report;
  const TriangleMesh imported = import_surfaces({file}, ImportOptions{}, false, &report);
  // 320 triangles stored with 960 separate corners share 162 vertices.
  EXPECT_EQ(report.n_input_triangles, 320U);
  EXPECT_EQ(imported.vertices_mm.size(), 162U);
  EXPECT_EQ(report.n_vertices_merged, report.n_input_vertices - 162U);
  EXPECT_EQ(euler_characteristic(imported), 2);  // a sphere
  expect_closed_and_consistent(imported);
}

TEST(ImportFormats, NearlyCoincidentCornersFromSeparatePartsAreMerged) {
  TempDir dir;
  const TriangleMesh sphere = icosphere(kRadius, 2, kCentre);
  // The upper and lower halves in two files; the lower one's copy of the seam is shifted by 1e-7 of
  // the diagonal, ten times below the default merge tolerance, as rounding by another tool would.
  TriangleMesh upper;
  TriangleMesh lower;
  upper.vertices_mm = sphere.vertices_mm;
  lower.vertices_mm = sphere.vertices_mm;
  for (Vec3& p : lower.vertices_mm) p[0] += 1e-7 * 2 * std::sqrt(3.0) * kRadius;
  for (const auto& t : sphere.triangles) {
    const double z =
        (sphere.vertices_mm[t[0]][2] + sphere.vertices_mm[t[1]][2] + sphere.vertices_mm[t[2]][2]) / 3;
    (z > kCentre[2] ? upper : lower).triangles.push_back(t);
  }
  write_ascii_stl(dir / "upper.stl", upper);
  write_ascii_stl(dir / "lower.stl", lower);
  ImportReport report;
  const TriangleMesh imported =
      import_surfaces({dir / "upper.stl", dir / "lower.stl"}, ImportOptions{}, false, &report);
  EXPECT_EQ(report.n_parts, 2U);
  EXPECT_EQ(imported.vertices_mm.size(), 162U);
  EXPECT_EQ(report.n_holes_filled, 0U);
  expect_closed_and_consistent(imported);
  EXPECT_EQ(euler_characteristic(imported), 2);
  // The shift moves half the vertices by 3.5e-6 mm: a volume change of order area·shift ≪ 1e-5 relative.
  EXPECT_NEAR(volume_of(imported), volume_of(sphere), 1e-5 * volume_of(sphere));
}

TEST(ImportFrames, RasFlagNegatesXAndY) {
  TempDir dir;
  const TriangleMesh cube = box({10, 20, 30}, {12, 24, 36});
  const auto file = dir / "cube.stl";
  write_binary_stl(file, cube, "no frame tag");
  ImportOptions options;
  options.ras = true;
  const TriangleMesh imported = import_surface(file, options);
  TriangleMesh expected = cube;
  for (Vec3& p : expected.vertices_mm) p = {-p[0], -p[1], p[2]};
  expect_same_vertex_set(imported, expected, 0.0);  // negation is exact
  // x,y → −x,−y is a rotation by π about z: the volume keeps its sign and size.
  EXPECT_NEAR(volume_of(imported), 2.0 * 4.0 * 6.0, 1e-9);
}

TEST(ImportFrames, SlicerSpaceTagIsHonoured) {
  TempDir dir;
  const TriangleMesh cube = box({10, 20, 30}, {12, 24, 36});
  TriangleMesh flipped = cube;
  for (Vec3& p : flipped.vertices_mm) p = {-p[0], -p[1], p[2]};

  write_binary_stl(dir / "ras.stl", cube, "3D Slicer output. SPACE=RAS");
  expect_same_vertex_set(import_surface(dir / "ras.stl", ImportOptions{}), flipped, 0.0);

  write_ascii_stl(dir / "ras_ascii.stl", cube, "3D Slicer output. SPACE=RAS");
  expect_same_vertex_set(import_surface(dir / "ras_ascii.stl", ImportOptions{}), flipped, 0.0);

  // A file that declares LPS is not flipped, even when the user asked for RAS.
  write_binary_stl(dir / "lps.stl", cube, "3D Slicer output. SPACE=LPS");
  ImportOptions ras;
  ras.ras = true;
  ImportReport report;
  expect_same_vertex_set(import_surfaces({dir / "lps.stl"}, ras, false, &report), cube, 0.0);
  ASSERT_FALSE(report.notes.empty());
  EXPECT_NE(report.notes.front().find("SPACE=LPS"), std::string::npos);

  write_obj(dir / "ras.obj", cube, "3D Slicer output. SPACE=RAS");
  expect_same_vertex_set(import_surface(dir / "ras.obj", ImportOptions{}), flipped, 0.0);
  write_ply(dir / "ras.ply", cube, "SPACE=RAS");
  expect_same_vertex_set(import_surface(dir / "ras.ply", ImportOptions{}), flipped, 0.0);
  write_legacy_vtk(dir / "ras.vtk", cube, "3D Slicer output. SPACE=RAS");
  expect_same_vertex_set(import_surface(dir / "ras.vtk", ImportOptions{}), flipped, 0.0);
  write_vtp(dir / "ras.vtp", cube, "RAS");
  expect_same_vertex_set(import_surface(dir / "ras.vtp", ImportOptions{}), flipped, 0.0);
}

TEST(ImportUnits, CentimetresAndMetresBecomeMillimetres) {
  TempDir dir;
  const TriangleMesh cube = box({1, 2, 3}, {2, 4, 6});  // 1 × 2 × 3 units
  write_off(dir / "cube.off", cube);
  for (const auto& [unit, mm_per_unit] :
       {std::pair{LengthUnit::kCentimetre, 10.0}, std::pair{LengthUnit::kMetre, 1000.0}}) {
    ImportOptions options;
    options.unit = unit;
    const TriangleMesh imported = import_surface(dir / "cube.off", options);
    TriangleMesh expected = cube;
    for (Vec3& p : expected.vertices_mm) {
      for (double& x : p) x *= mm_per_unit;
    }
    // One rounding in the product of exact small integers and the scale.
    expect_same_vertex_set(imported, expected, 1e-12 * max_abs_coordinate(expected));
    const double expected_volume = 6.0 * std::pow(mm_per_unit, 3);
    EXPECT_NEAR(signed_volume_mm3(imported), expected_volume, 1e-12 * expected_volume);
  }
}

TEST(ImportOrientation, InwardAndMixedFacesAreReorientedOutward) {
  TempDir dir;
  const TriangleMesh sphere = icosphere(kRadius, 2, kCentre);
  TriangleMesh inward = sphere;
  for (auto& t : inward.triangles) std::swap(t[1], t[2]);
  ASSERT_LT(volume_of(inward), 0.0);
  write_ply(dir / "inward.ply", inward);
  ImportReport report;
  TriangleMesh imported = import_surfaces({dir / "inward.ply"}, ImportOptions{}, false, &report);
  expect_round_trip(imported, sphere);
  EXPECT_EQ(report.n_faces_flipped, sphere.triangles.size());

  TriangleMesh mixed = sphere;
  std::size_t n_flipped = 0;
  for (std::size_t i = 0; i < mixed.triangles.size(); i += 3) {
    std::swap(mixed.triangles[i][1], mixed.triangles[i][2]);
    ++n_flipped;
  }
  write_obj(dir / "mixed.obj", mixed);
  imported = import_surfaces({dir / "mixed.obj"}, ImportOptions{}, false, &report);
  expect_round_trip(imported, sphere);
  EXPECT_EQ(report.n_faces_flipped, n_flipped);
  // Outward means every face normal points away from the centre (a convex body around it).
  for (const auto& t : imported.triangles) {
    const Vec3 n = facet_normal(imported, t);
    const Vec3& a = imported.vertices_mm[static_cast<std::size_t>(t[0])];
    EXPECT_GT(n[0] * (a[0] - kCentre[0]) + n[1] * (a[1] - kCentre[1]) + n[2] * (a[2] - kCentre[2]), 0.0);
  }
}

TEST(ImportOrientation, NestedShellBoundsTheVolumeBetween) {
  TempDir dir;
  const TriangleMesh outer = icosphere(kRadius, 2, kCentre);
  const TriangleMesh inner = icosphere(kRadius / 2, 2, kCentre);  // also outward in the file
  write_obj(dir / "hollow.obj", append(outer, inner));
  ImportReport report;
  const TriangleMesh imported = import_surfaces({dir / "hollow.obj"}, ImportOptions{}, false, &report);
  EXPECT_EQ(report.n_components, 2U);
  expect_closed_and_consistent(imported);
  const double expected = volume_of(outer) - volume_of(inner);  // the inner shell must face inward
  EXPECT_NEAR(volume_of(imported), expected, kFloatVolumeRelTolerance * expected);
}

TEST(ImportClean, DegenerateAndDuplicateFacesAreRemoved) {
  TempDir dir;
  TriangleMesh cube = box({0, 0, 0}, {4, 4, 4});
  // Split edge (0,2) at its midpoint m on one side only and close the gap with the zero-area cap
  // (0, 2, m): the mesh stays closed but has a face of three distinct collinear corners.
  // Face {0, 2, 3} uses edge 0→2; face {0, 4, 6}+{0, 6, 2} uses 2→0.
  const int m = static_cast<int>(cube.vertices_mm.size());
  cube.vertices_mm.push_back({0, 2, 0});
  for (auto& t : cube.triangles) {
    if (t == std::array<int, 3>{0, 2, 3}) t = {0, m, 3};
  }
  cube.triangles.push_back({m, 2, 3});
  cube.triangles.push_back({0, 2, m});
  TriangleMesh with_junk = cube;
  with_junk.triangles.push_back({1, 1, 5});               // repeated index
  with_junk.triangles.push_back(with_junk.triangles[3]);  // exact duplicate
  write_obj(dir / "junk.obj", with_junk);
  ImportReport report;
  const TriangleMesh imported = import_surfaces({dir / "junk.obj"}, ImportOptions{}, false, &report);
  EXPECT_GE(report.n_degenerate_removed, 2U);  // the repeated-index face and the zero-area cap
  EXPECT_EQ(report.n_duplicates_removed, 1U);
  expect_closed_and_consistent(imported);
  EXPECT_EQ(euler_characteristic(imported), 2);
  EXPECT_NEAR(volume_of(imported), 64.0, 1e-9);  // 4³; the removed faces enclose nothing
  for (const auto& t : imported.triangles) {
    const Vec3& a = imported.vertices_mm[static_cast<std::size_t>(t[0])];
    const Vec3& b = imported.vertices_mm[static_cast<std::size_t>(t[1])];
    const Vec3& c = imported.vertices_mm[static_cast<std::size_t>(t[2])];
    const Vec3 u{b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const Vec3 w{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double twice_area =
        std::hypot(u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]);
    EXPECT_GT(twice_area, 1e-9);  // no face left with zero area (the mesh's faces are ~4 mm²)
  }
}

TEST(ImportHoles, SmallHoleIsFilled) {
  TempDir dir;
  const TriangleMesh sphere = icosphere(kRadius, 3, kCentre);
  // Remove the fan of faces around vertex 0 (5 faces: an icosahedron corner): a 5-edge hole.
  TriangleMesh holed = sphere;
  double fan_area = 0.0;
  holed.triangles.clear();
  for (const auto& t : sphere.triangles) {
    if (t[0] == 0 || t[1] == 0 || t[2] == 0) {
      const Vec3& a = sphere.vertices_mm[t[0]];
      const Vec3& b = sphere.vertices_mm[t[1]];
      const Vec3& c = sphere.vertices_mm[t[2]];
      const Vec3 u{b[0] - a[0], b[1] - a[1], b[2] - a[2]};
      const Vec3 w{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
      fan_area +=
          0.5 * std::hypot(u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]);
      continue;
    }
    holed.triangles.push_back(t);
  }
  ASSERT_EQ(sphere.triangles.size() - holed.triangles.size(), 5U);
  write_binary_stl(dir / "holed.stl", holed);
  ImportReport report;
  const TriangleMesh imported = import_surfaces({dir / "holed.stl"}, ImportOptions{}, false, &report);
  EXPECT_EQ(report.n_holes_filled, 1U);
  expect_closed_and_consistent(imported);
  EXPECT_EQ(euler_characteristic(imported), 2);
  // The patch and the removed fan both lie in the convex hull of the removed vertex and the hole's
  // boundary, whose volume is at most the fan's area times the vertex's height above the boundary
  // (< the fan's edge length ≈ 0.16 R); the volume changes by no more than that.
  const double bound = fan_area * 0.2 * kRadius;
  EXPECT_NEAR(volume_of(imported), volume_of(sphere), bound);
  EXPECT_GT(volume_of(imported), 0.0);

  ImportOptions no_repair;
  no_repair.repair = false;
  try {
    import_surface(dir / "holed.stl", no_repair);
    FAIL() << "a hole with repair off must be refused";
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), dir / "holed.stl");
    EXPECT_NE(e.problem().find("not a closed surface: 1 hole"), std::string::npos) << e.what();
    EXPECT_NE(e.problem().find("5 boundary edges"), std::string::npos) << e.what();
    EXPECT_NE(e.problem().find("repair is off"), std::string::npos) << e.what();
  }
}

TEST(ImportHoles, LargeHoleIsRefusedUnlessOpenIsAllowed) {
  TempDir dir;
  const TriangleMesh sphere = icosphere(kRadius, 3, kCentre);
  TriangleMesh cut = sphere;
  cut.triangles.clear();
  for (const auto& t : sphere.triangles) {
    const double z =
        (sphere.vertices_mm[t[0]][2] + sphere.vertices_mm[t[1]][2] + sphere.vertices_mm[t[2]][2]) / 3;
    if (z < kCentre[2] + 0.5 * kRadius) cut.triangles.push_back(t);
  }
  const std::size_t n_boundary_edges = topology_of(cut).n_boundary_edges;
  ASSERT_GT(n_boundary_edges, 20U);
  const auto file = dir / "cut.stl";
  write_binary_stl(file, cut);
  try {
    import_surface(file, ImportOptions{});
    FAIL() << "a cap-sized opening must be refused";
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), file);
    EXPECT_NE(e.problem().find("not a closed surface: 1 hole with " + std::to_string(n_boundary_edges) +
                               " boundary edges"),
              std::string::npos)
        << e.what();
  }
  ImportReport report;
  const TriangleMesh open = import_surfaces({file}, ImportOptions{}, true, &report);
  EXPECT_EQ(report.n_boundary_loops, 1U);
  EXPECT_EQ(report.n_holes_filled, 0U);
  EXPECT_EQ(topology_of(open).n_boundary_edges, n_boundary_edges);
  EXPECT_EQ(topology_of(open).n_repeated_directed, 0U);
  // Outward although open: every normal points away from the sphere's centre.
  for (const auto& t : open.triangles) {
    const Vec3 n = facet_normal(open, t);
    const Vec3& a = open.vertices_mm[static_cast<std::size_t>(t[0])];
    EXPECT_GT(n[0] * (a[0] - kCentre[0]) + n[1] * (a[1] - kCentre[1]) + n[2] * (a[2] - kCentre[2]), 0.0);
  }
}

TEST(ImportClean, OverlappingPartsAreReportedAsIntersecting) {
  TempDir dir;
  // Two spheres whose centres are one radius apart: their surfaces cross along a circle.
  write_binary_stl(dir / "a.stl", icosphere(kRadius, 2, kCentre));
  write_binary_stl(dir / "b.stl", icosphere(kRadius, 2, {kCentre[0] + kRadius, kCentre[1], kCentre[2]}));
  ImportReport report;
  const TriangleMesh imported =
      import_surfaces({dir / "a.stl", dir / "b.stl"}, ImportOptions{}, false, &report);
  EXPECT_EQ(report.n_components, 2U);
  expect_closed_and_consistent(imported);
  // The intersection circle (radius √3/2·R ≈ 8.7 mm) crosses faces about 1.6 mm wide: dozens of pairs.
  EXPECT_GT(report.n_self_intersections, 20U);
  const bool warned = std::any_of(report.notes.begin(), report.notes.end(), [](const std::string& note) {
    return note.find("intersect") != std::string::npos;
  });
  EXPECT_TRUE(warned);
}

// Found by fuzz/fuzz_stl.cpp: a closed surface whose faces all have zero area came out of the
// clean-up empty and CGAL's orientation then read an empty vector (UBSan: load of a null pointer).
TEST(ImportClean, SurfaceOfOnlyZeroAreaFacesIsRefused) {
  TempDir dir;
  // A tetrahedron's connectivity (closed, manifold) on four distinct collinear points.
  TriangleMesh flat;
  flat.vertices_mm = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}};
  flat.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  write_ascii_stl(dir / "flat.stl", flat);
  try {
    import_surface(dir / "flat.stl", ImportOptions{});
    FAIL() << "a surface enclosing nothing must be refused";
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), dir / "flat.stl");
    EXPECT_NE(e.problem().find("zero area"), std::string::npos) << e.what();
  }
}

TEST(ImportManifold, EdgeSharedByFourFacesIsRefused) {
  TempDir dir;
  // Two unit cubes meeting along the edge x = y = 1.
  const TriangleMesh pair = append(box({0, 0, 0}, {1, 1, 1}), box({1, 1, 0}, {2, 2, 1}));
  write_obj(dir / "pair.obj", pair);
  try {
    import_surface(dir / "pair.obj", ImportOptions{});
    FAIL() << "a non-manifold edge must be refused";
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), dir / "pair.obj");
    EXPECT_NE(e.problem().find("non-manifold: edge ("), std::string::npos) << e.what();
    EXPECT_NE(e.problem().find("shared by 4 faces"), std::string::npos) << e.what();
  }
}

TEST(ImportManifold, CubesTouchingAtACornerAreSplitByRepairOnly) {
  TempDir dir;
  const TriangleMesh pair = append(box({0, 0, 0}, {1, 1, 1}), box({1, 1, 1}, {2, 2, 2}));
  write_obj(dir / "corner.obj", pair);
  ImportReport report;
  const TriangleMesh imported = import_surfaces({dir / "corner.obj"}, ImportOptions{}, false, &report);
  EXPECT_EQ(report.n_nonmanifold_split, 1U);
  EXPECT_EQ(report.n_components, 2U);
  EXPECT_EQ(imported.vertices_mm.size(), 16U);
  expect_closed_and_consistent(imported);
  EXPECT_NEAR(volume_of(imported), 2.0, 1e-12);  // two unit cubes, exact coordinates

  ImportOptions no_repair;
  no_repair.repair = false;
  try {
    import_surface(dir / "corner.obj", no_repair);
    FAIL() << "a non-manifold vertex with repair off must be refused";
  } catch (const Error& e) {
    EXPECT_NE(e.problem().find("non-manifold: vertex"), std::string::npos) << e.what();
    EXPECT_NE(e.problem().find("(1, 1, 1)"), std::string::npos) << e.what();
  }
}

// Importing `file` is refused with an Error that names it and whose problem contains `problem`.
void expect_import_refused(const std::filesystem::path& file, const std::string& problem) {
  try {
    import_surface(file, ImportOptions{});
    ADD_FAILURE() << file << " was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), file) << e.what();
    EXPECT_NE(std::string(e.what()).find(problem), std::string::npos) << e.what();
  }
}

// Issue 16: a surface that bounds no volume (here a closed tetrahedron whose four vertices lie in one
// plane) was refused as "inside-out", naming the output file. It is refused as flat, naming the input.
TEST(ImportErrors, ASurfaceBoundingNoVolumeIsRefusedNamingTheInput) {
  TempDir dir;
  {
    const double v[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0.3, 0.3, 0}};
    const int faces[4][3] = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {2, 0, 3}};
    std::ofstream stl(dir / "one.stl");
    stl << "solid fin\n";
    for (const auto& f : faces) {
      stl << "facet normal 0 0 1\nouter loop\n";
      for (int k : f) stl << "vertex " << v[k][0] << " " << v[k][1] << " " << v[k][2] << "\n";
      stl << "endloop\nendfacet\n";
    }
    stl << "endsolid fin\n";
  }
  try {
    run_import({dir / "one.stl"}, dir / "out.stl", ImportOptions{}, false);
    ADD_FAILURE() << "a single triangle was imported";
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), dir / "one.stl") << e.what();
    EXPECT_NE(e.problem().find("encloses no volume"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "out.stl"));
}

TEST(ImportErrors, BadFilesNameTheFileAndTheProblem) {
  TempDir dir;
  expect_import_refused(dir / "missing.stl", "no such file");
  std::ofstream(dir / "empty.stl").close();
  expect_import_refused(dir / "empty.stl", "empty file");
  std::ofstream(dir / "mesh.txt") << "not a mesh\n";
  expect_import_refused(dir / "mesh.txt", "unknown surface format '.txt'");
  std::filesystem::create_directories(dir / "MESHES_VTK");
  expect_import_refused(dir / "MESHES_VTK", "is a folder");

  // A binary STL announcing 1000 triangles but holding one.
  {
    std::ofstream out(dir / "truncated.stl", std::ios::binary);
    char header[80] = "truncated";
    out.write(header, sizeof header);
    put(out, std::uint32_t{1000});
    for (int i = 0; i < 12; ++i) put(out, 1.0F * static_cast<float>(i));
    put(out, std::uint16_t{0});
  }
  expect_import_refused(dir / "truncated.stl", "");
  std::ofstream(dir / "garbage.obj") << "\x01\x02 this is not geometry\n";
  expect_import_refused(dir / "garbage.obj", "");
  std::ofstream(dir / "garbage.vtp") << "<VTKFile type=\"PolyData\"><broken";
  expect_import_refused(dir / "garbage.vtp", "");
  std::ofstream(dir / "garbage.ply") << "ply\nformat ascii 1.0\nelement vertex 3\nend_header\n1 2\n";
  expect_import_refused(dir / "garbage.ply", "");
  // Only a point cloud: no surface.
  std::ofstream(dir / "points.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  expect_import_refused(dir / "points.obj", "");
  // Wrong VTK data set types: a legacy image volume and an XML image named as a surface.
  std::ofstream(dir / "image.vtk") << "# vtk DataFile Version 3.0\nimage\nASCII\nDATASET STRUCTURED_POINTS\n"
                                      "DIMENSIONS 2 2 2\nSPACING 1 1 1\nORIGIN 0 0 0\nPOINT_DATA 8\n"
                                      "SCALARS v float 1\nLOOKUP_TABLE default\n0 1 2 3 4 5 6 7\n";
  expect_import_refused(dir / "image.vtk", "not a legacy VTK polydata file");
  std::ofstream(dir / "image.vtp")
      << "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"0.1\">\n"
         "<ImageData WholeExtent=\"0 1 0 1 0 1\" Origin=\"0 0 0\" Spacing=\"1 1 1\">\n"
         "<Piece Extent=\"0 1 0 1 0 1\"></Piece>\n</ImageData>\n</VTKFile>\n";
  expect_import_refused(dir / "image.vtp", "not a readable VTK XML polydata file");
}

// A PLY whose header declares more vertices or faces than its body holds: assimp would read it with
// copies standing in for the missing ones. ASCII and binary, vertices and faces, are each refused
// with both counts.
TEST(ImportErrors, PlyHoldingFewerElementsThanDeclaredIsRefused) {
  TempDir dir;
  const TriangleMesh cube = box({0, 0, 0}, {10, 10, 10});  // 8 vertices, 12 triangles
  const auto header = [&](const std::string& format, std::size_t n_vertices, std::size_t n_faces) {
    return "ply\nformat " + format + " 1.0\nelement vertex " + std::to_string(n_vertices) +
           "\nproperty float x\nproperty float y\nproperty float z\nelement face " + std::to_string(n_faces) +
           "\nproperty list uchar int vertex_indices\nend_header\n";
  };
  std::ostringstream ascii_vertices, ascii_faces;
  for (const Vec3& p : cube.vertices_mm) ascii_vertices << p[0] << " " << p[1] << " " << p[2] << "\n";
  for (const auto& t : cube.triangles) ascii_faces << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
  std::ofstream(dir / "more_vertices.ply")
      << header("ascii", 20, 12) << ascii_vertices.str() << ascii_faces.str();
  // 20 vertices take the 8 vertex lines and 3 of the face lines' values: the faces then run out, and
  // the line count shows that the vertex count is the wrong one.
  expect_import_refused(
      dir / "more_vertices.ply",
      "the header declares 12 face elements, the file holds 3; the body has 20 lines for the 32 "
      "elements the header declares");
  std::ofstream(dir / "more_faces.ply")
      << header("ascii", 8, 30) << ascii_vertices.str() << ascii_faces.str();
  expect_import_refused(dir / "more_faces.ply", "the header declares 30 face elements, the file holds 12");

  const auto write_binary = [&](const std::filesystem::path& file, std::size_t n_vertices,
                                std::size_t n_faces, std::size_t n_faces_written) {
    std::ofstream out(file, std::ios::binary);
    out << header("binary_little_endian", n_vertices, n_faces);
    for (const Vec3& p : cube.vertices_mm) {
      for (double x : p) put(out, static_cast<float>(x));
    }
    for (std::size_t f = 0; f < n_faces_written; ++f) {
      put(out, std::uint8_t{3});
      for (int v : cube.triangles[f]) put(out, static_cast<std::int32_t>(v));
    }
  };
  // 1000 declared vertices, 8 written: 8 vertices and 12 faces (8 × 12 + 12 × 13 bytes) are 21 vertices'
  // bytes.
  write_binary(dir / "binary_more_vertices.ply", 1000, 12, 12);
  expect_import_refused(dir / "binary_more_vertices.ply",
                        "the header declares 1000 vertex elements, the file holds 21");
  write_binary(dir / "binary_cut_faces.ply", 8, 12, 5);
  expect_import_refused(dir / "binary_cut_faces.ply",
                        "the header declares 12 face elements, the file holds 5");
  // The same file whole is read.
  write_binary(dir / "binary_whole.ply", 8, 12, 12);
  EXPECT_EQ(import_surface(dir / "binary_whole.ply", ImportOptions{}).triangles.size(), 12u);
}

// Issue 16 (found by scripts/bad_input_sweep.sh): a legacy VTK file declaring 500 more POINTS than it
// holds was read as valid (VTK's reader fills the missing points with zeros and says so only in its
// log), and one declaring more POLYGONS than it holds, or cut inside them, crashed `import` inside
// VTK (SIGSEGV). The body is now walked against its header first: each is refused naming the file,
// the section and both counts, as VTK writes them (ASCII and binary, file versions 4.2 and 5.1) and as
// written by hand (version 3.0).
TEST(ImportErrors, LegacyVtkHoldingOtherCountsThanDeclaredIsRefused) {
  TempDir dir;
  const TriangleMesh cube = box({0, 0, 0}, {10, 10, 10});  // 8 points, 12 triangles
  const auto with_vtk = [&](const std::filesystem::path& file, bool binary, int version) {
    auto writer = vtkSmartPointer<vtkPolyDataWriter>::New();
    writer->SetInputData(to_polydata(cube));
    writer->SetFileName(file.c_str());
    writer->SetFileVersion(version);
    if (binary) writer->SetFileTypeToBinary();
    ASSERT_EQ(writer->Write(), 1);
  };
  const auto cut = [](const std::filesystem::path& from, const std::filesystem::path& to,
                      std::size_t n_bytes) {
    const std::string bytes = read_file_bytes(from);
    std::ofstream(to, std::ios::binary) << bytes.substr(0, n_bytes);
  };
  for (const bool binary : {false, true}) {
    for (const int version : {42, 51}) {
      const std::string stem = (binary ? "binary_" : "ascii_") + std::to_string(version);
      SCOPED_TRACE(stem);
      const auto whole = dir / (stem + ".vtk");
      with_vtk(whole, binary, version);
      EXPECT_EQ(import_surface(whole, ImportOptions{}).triangles.size(), 12u);
      const std::string bytes = read_file_bytes(whole);
      const std::size_t cells = bytes.find("POLYGONS");
      // Cut a third of the way into the points, and a third of the way into the cells.
      const std::size_t points = bytes.find("POINTS");
      cut(whole, dir / (stem + "_cut_points.vtk"), points + (cells - points) / 3);
      expect_import_refused(dir / (stem + "_cut_points.vtk"),
                            "the header declares 8 points, the file holds ");
      cut(whole, dir / (stem + "_cut_cells.vtk"), cells + (bytes.size() - cells) / 3);
      // Version 5.1 keeps the cells in an OFFSETS and a CONNECTIVITY array: the cut falls in or between them.
      expect_import_refused(
          dir / (stem + "_cut_cells.vtk"),
          version == 42 ? "the header declares 12 polygons, the file holds " : "(truncated file");
    }
  }
  const auto by_hand = [&](const std::filesystem::path& file, std::size_t n_points,
                           const std::string& polygons) {
    std::ofstream out(file);
    out << "# vtk DataFile Version 3.0\nby hand\nASCII\nDATASET POLYDATA\nPOINTS " << n_points << " float\n";
    for (const Vec3& p : cube.vertices_mm) out << p[0] << " " << p[1] << " " << p[2] << "\n";
    out << polygons << "\n";
    for (const auto& t : cube.triangles) out << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
  };
  by_hand(dir / "more_points.vtk", 508, "POLYGONS 12 48");
  expect_import_refused(dir / "more_points.vtk", "the header declares 508 points, the file holds 8");
  by_hand(dir / "fewer_points.vtk", 6, "POLYGONS 12 48");
  expect_import_refused(dir / "fewer_points.vtk", "holds more values than its header line declares");
  by_hand(dir / "more_polygons.vtk", 8, "POLYGONS 20 80");
  expect_import_refused(dir / "more_polygons.vtk", "the header declares 20 polygons, the file holds 12");
  by_hand(dir / "wrong_size.vtk", 8, "POLYGONS 12 50");
  expect_import_refused(dir / "wrong_size.vtk",
                        "the header declares 12 polygons in 50 values, the cells hold 48");
  std::string nul = read_file_bytes(dir / "more_points.vtk");
  nul.replace(nul.find("POINTS 508"), 10, "POINTS 8");
  nul.insert(nul.find("\n", nul.find("POINTS 8")) + 2, std::string(4, '\0'));
  std::ofstream(dir / "nul.vtk", std::ios::binary) << nul;
  expect_import_refused(dir / "nul.vtk", "value '0\?\?\?\?' is not a number (a corrupt file)");
  by_hand(dir / "whole.vtk", 8, "POLYGONS 12 48");
  EXPECT_EQ(import_surface(dir / "whole.vtk", ImportOptions{}).triangles.size(), 12u);
}

// Issue 16: the walk stopped at POINT_DATA, and VTK's reader fills an attribute array cut short with
// zeros (a centerline's radii cut at half were read as a taper to 0). The attributes and field arrays
// VTK writes (scalars with their lookup table, normals, a field array; ASCII and binary, versions 4.2
// and 5.1, which adds METADATA) are walked too: whole files read, files cut inside them are refused
// naming the array.
TEST(ImportErrors, LegacyVtkAttributesHoldingFewerValuesThanDeclaredAreRefused) {
  TempDir dir;
  const TriangleMesh cube = box({0, 0, 0}, {10, 10, 10});
  vtkSmartPointer<vtkPolyData> polydata = to_polydata(cube);
  const auto point_array = [&](const char* name, int components) {
    auto array = vtkSmartPointer<vtkDoubleArray>::New();
    array->SetName(name);
    array->SetNumberOfComponents(components);
    for (vtkIdType i = 0; i < polydata->GetNumberOfPoints() * components; ++i)
      array->InsertNextValue(0.5 + i);
    return array;
  };
  polydata->GetPointData()->SetScalars(point_array("Radius", 1));
  polydata->GetPointData()->SetNormals(point_array("Normals", 3));
  polydata->GetPointData()->AddArray(point_array("Distance", 2));
  auto label = vtkSmartPointer<vtkIntArray>::New();
  label->SetName("Label");
  label->InsertNextValue(7);
  polydata->GetFieldData()->AddArray(label);
  for (const bool binary : {false, true}) {
    for (const int version : {42, 51}) {
      const std::string stem = (binary ? "binary_" : "ascii_") + std::to_string(version);
      SCOPED_TRACE(stem);
      const auto whole = dir / (stem + ".vtk");
      auto writer = vtkSmartPointer<vtkPolyDataWriter>::New();
      writer->SetInputData(polydata);
      writer->SetFileName(whole.c_str());
      writer->SetFileVersion(version);
      if (binary) writer->SetFileTypeToBinary();
      ASSERT_EQ(writer->Write(), 1);
      EXPECT_EQ(import_surface(whole, ImportOptions{}).triangles.size(), 12u);
      // Cut in the middle of the last point array's values.
      const std::string bytes = read_file_bytes(whole);
      const std::size_t distance = bytes.find("Distance 2 8");
      ASSERT_NE(distance, std::string::npos);
      const std::size_t values = bytes.find('\n', distance) + 1;
      std::ofstream(dir / (stem + "_cut.vtk"), std::ios::binary) << bytes.substr(0, values + 40);
      expect_import_refused(dir / (stem + "_cut.vtk"),
                            "FIELD FieldData Distance: the header declares 16 values");
    }
  }
}

// Issue 16 (found by scripts/bad_input_sweep.sh): a PLY cut inside its header sent assimp into an
// endless loop (`import` ran until killed); it is refused as truncated.
TEST(ImportErrors, PlyCutInsideItsHeaderIsRefused) {
  TempDir dir;
  std::ofstream(dir / "cut.ply") << "ply\nformat ascii 1.0\nel";
  try {
    import_surface(dir / "cut.ply", ImportOptions{});
    ADD_FAILURE() << "a PLY without end_header was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), dir / "cut.ply") << e.what();
    EXPECT_NE(e.problem().find("end_header"), std::string::npos) << e.what();
  }
}

TEST(ImportWrite, StlAndVtpRoundTrip) {
  TempDir dir;
  const TriangleMesh sphere = icosphere(kRadius, 2, kCentre);
  write_stl(dir / "out.stl", sphere);
  // The header carries the frame for 3D Slicer.
  {
    std::ifstream in(dir / "out.stl", std::ios::binary);
    std::string header(80, '\0');
    in.read(header.data(), 80);
    EXPECT_NE(header.find("SPACE=LPS"), std::string::npos);
  }
  EXPECT_EQ(std::filesystem::file_size(dir / "out.stl"), 84U + 50U * sphere.triangles.size());
  expect_round_trip(import_surface(dir / "out.stl", ImportOptions{}), sphere);

  write_surface(dir / "out.vtp", sphere);
  // VTP stores doubles: the round trip is exact.
  const TriangleMesh back = import_surface(dir / "out.vtp", ImportOptions{});
  expect_same_vertex_set(back, sphere, 0.0);
  EXPECT_NEAR(volume_of(back), volume_of(sphere), 1e-12 * volume_of(sphere));
  EXPECT_NEAR(signed_volume_mm3(back), volume_of(sphere), 1e-12 * volume_of(sphere));

  EXPECT_THROW(write_surface(dir / "out.obj", sphere), Error);
}

TEST(ImportCommand, WritesTheSurfaceAndAManifest) {
  TempDir dir;
  const TriangleMesh cube = box({0, 0, 0}, {2, 3, 4});
  write_binary_stl(dir / "cube.stl", cube, "3D Slicer output. SPACE=RAS");
  CLI::App app;
  setup_import_command(app);
  const std::string args =
      (dir / "cube.stl").string() + " --output " + (dir / "out" / "cube.vtp").string() + " --units cm";
  app.parse(args, false);
  ASSERT_TRUE(std::filesystem::exists(dir / "out" / "cube.vtp"));
  EXPECT_TRUE(std::filesystem::exists(dir / "out" / "manifest.json"));
  const TriangleMesh written = import_surface(dir / "out" / "cube.vtp", ImportOptions{});
  // RAS tag → x, y negated; cm → ×10; the VTP's LengthUnit=mm keeps the second import in mm.
  TriangleMesh expected = cube;
  for (Vec3& p : expected.vertices_mm) p = {-10 * p[0], -10 * p[1], 10 * p[2]};
  expect_same_vertex_set(written, expected, 1e-9);
  EXPECT_NEAR(volume_of(written), 24000.0, 1e-6);  // 20 × 30 × 40 mm³
}

TEST(ImportOptionsCheck, RejectsBadTolerances) {
  ImportOptions options;
  options.merge_tolerance = -1.0;
  EXPECT_THROW(options.check(), Error);
  options = ImportOptions{};
  options.max_hole_fraction = std::nan("");
  EXPECT_THROW(options.check(), Error);
  EXPECT_NO_THROW(ImportOptions{}.check());
}

}  // namespace
}  // namespace hepaflow
