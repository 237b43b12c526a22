// The pipeline on real vessel data, against properties a correct tree must have (issue "Real scans"):
//  - MSD Task08 case 002 (automatic liver and vessel label maps, 0.95 × 0.95 × 3.75 mm voxels): two
//    label maps as one segment input, the portal vein clipped to 10 mm of the liver: the root is the
//    widest vessel, it starts where the trunk enters the margin, every outlet lies within the margin,
//    none on the inlet's cap, none twice; at most 20% of the terminals are shorter than two parent
//    radii and no junction has more than 4 daughters; perfuse leaves out an outlet far from the tissue.
//    The hepatic veins of the same map keep the same two bounds.
//  - SimVascular's demo aorta (closed surface in cm, caps labelled by ModelFaceID): the inlet is on
//    the inlet cap (face 3), one outlet on each iliac cap (faces 4, 5), no spur on the inlet's cap;
//    its whitespace inflow.flow reads.
//  - The SPL/NA-MIC atlas' portal vein in three overlapping parts: stitching them is refused as
//    inside-out, their union encloses no more than the parts and no less than the largest part, and
//    the centerline and graph stages run on it.
// Numbers are printed as "measured:" lines; tolerances are justified where they are set.
#include <gtest/gtest.h>
#include <unistd.h>
#include <vtkCellData.h>
#include <vtkDataArray.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#include <vtkXMLPolyDataReader.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>

#include "centerlines/centerlines.h"
#include "graph/graph_stage.h"
#include "graph/network.h"
#include "perfusion/perfuse.h"
#include "pipeline/error.h"
#include "pipeline/progress.h"
#include "segmentation/clip.h"
#include "segmentation/import_command.h"
#include "segmentation/segment.h"
#include "segmentation/surface.h"
#include "segmentation/volume_io.h"
#include "solver/inflow.h"
#include "tests/graph/centerline_paths.h"

namespace hepaflow {
namespace {

namespace fs = std::filesystem;
using Point = std::array<double, 3>;

fs::path real_data() {
  if (const char* env = std::getenv("HEPAFLOW_REAL_DATA")) return env;
  return fs::path("..") / "shared" / "data" / "real";
}

#define REQUIRE_REAL_DATA(folder)          \
  if (!fs::exists(real_data() / (folder))) \
  GTEST_SKIP() << "no real data at " << (real_data() / (folder)) << " (set HEPAFLOW_REAL_DATA)"

fs::path temp_folder(const std::string& name) {
  const fs::path folder =
      fs::temp_directory_path() / ("hepaflow-real-" + std::to_string(::getpid()) + "-" + name);
  fs::remove_all(folder);
  fs::create_directories(folder);
  return folder;
}

double distance(const Point& a, const Point& b) { return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]); }

double max_radius(const Vessel& v) { return std::max(v.radius_in, v.radius_out); }

// Thick-slice spurs (3.75 mm slices): issue 14's bounds are at most 20% of the terminals shorter than
// two parent radii and no junction of more than 4 daughters (a vessel's true daughters part at distinct
// points, and a CT-resolved tree has short terminals where a small branch leaves a wide one, not as the
// rule).
struct ThickSliceShape {
  std::size_t n_terminals = 0;
  std::size_t n_short = 0;  // terminals shorter than two parent radii
  std::size_t most_daughters = 0;
  double short_share() const { return static_cast<double>(n_short) / static_cast<double>(n_terminals); }
};

ThickSliceShape thick_slice_shape(const Network& network) {
  ThickSliceShape shape;
  shape.n_terminals = network.terminal_ids().size();
  for (const Vessel& v : network.vessels) {
    shape.most_daughters = std::max(shape.most_daughters, v.children.size());
    if (v.is_terminal() && v.length < 2.0 * network.vessels[static_cast<std::size_t>(*v.parent)].radius_out)
      ++shape.n_short;
  }
  return shape;
}

void expect_thick_slice_bounds(const ThickSliceShape& shape) {
  EXPECT_LE(shape.short_share(), 0.20);
  EXPECT_LE(shape.most_daughters, 4U);
}

class RealData : public ::testing::Test {
 protected:
  void SetUp() override { Progress::set_quiet(true); }
};

TEST_F(RealData, MsdPortalVeinClippedToTheLiverHasItsTrunkAsRootAndOutletsInTheMargin) {
  REQUIRE_REAL_DATA("msd_hepaticvessel_002");
  const fs::path dir = real_data() / "msd_hepaticvessel_002";
  const fs::path out = temp_folder("msd");
  constexpr double kMarginMm = 10.0;
  SegmentOptions options;
  options.input = {dir / "hepaticvessel_002_vsnet.nii.gz", dir / "hepaticvessel_002_liver.nii.gz"};
  options.output = out;
  options.qc = false;
  options.structures = {parse_structure_argument("portal_vein=2", true),
                        parse_structure_argument("liver=1", true)};
  parse_from_argument("liver=2", options.structures);
  parse_clip_argument("portal_vein=liver:10", options.structures);
  const SegmentReport report = run_segment(options);
  const StructureReport& pv = report.structures[0];
  std::printf("measured: portal vein %zu voxels before the clip, %zu after, %zu open ends\n",
              pv.n_voxels_before_clip, pv.n_voxels, pv.n_open_ends);
  // The label holds the splenic and mesenteric veins outside the liver: the clip must remove some.
  EXPECT_LT(pv.n_voxels, pv.n_voxels_before_clip);
  EXPECT_GE(pv.n_open_ends, 1U);
  // The second input's label 1 is the liver (a whole organ: more than 1e6 mm^3).
  EXPECT_GT(report.structures[1].mask_volume_mm3, 1e6);

  const TriangleMesh surface = read_centerline_surface(out / "portal_vein.stl", ImportOptions{});
  const CenterlineResult lines = compute_centerlines(surface, CenterlineOptions{}, "portal vein");
  const GraphResult graph =
      build_network(test::graph_paths(lines), LengthUnit::kMillimetre, GraphOptions{}, "portal vein");
  const Network& network = graph.network;

  // The root is the widest vessel (the trunk entering the hilum), up to the radius estimate's own
  // spread (5%: two vessels of one calibre may swap).
  double widest = 0.0;
  for (const Vessel& v : network.vessels) widest = std::max(widest, max_radius(v));
  EXPECT_GE(max_radius(network.root()), 0.95 * widest);

  // Distances to the liver mask, to place the inlet and the outlets.
  const Mask liver = [&] {
    Mask m;
    const LabelMap labels = read_label_map(out / "liver.mask.nii.gz");
    m.geometry = labels.geometry;
    m.voxels.assign(labels.voxels.begin(), labels.voxels.end());
    return m;
  }();
  const Volume to_liver = distance_to_mask_mm(liver);
  // The inlet is the trunk's cut: on the margin's level set. The cut runs along it at the surface's
  // vertices and the inlet is the opening's centroid; 2 mm (two in-plane voxels) of slack.
  const double inlet_d = sample_trilinear(to_liver, lines.inlet_mm);
  std::printf("measured: inlet %.2f mm from the liver (margin %.0f mm)\n", inlet_d, kMarginMm);
  EXPECT_NEAR(inlet_d, kMarginMm, 2.0);
  // Every outlet within the margin (the clip kept nothing beyond it; 1 mm for the smoothing and the
  // trilinear distance between voxel centres).
  double worst_outlet_d = 0.0;
  for (int id : network.terminal_ids()) {
    const auto& end = network.vessels[static_cast<std::size_t>(id)].points.back().position;
    worst_outlet_d = std::max(worst_outlet_d, sample_trilinear(to_liver, end));
  }
  EXPECT_LE(worst_outlet_d, kMarginMm + 1.0);
  // No outlet on the inlet's cap (within two inlet radii) and none traced twice.
  const double inlet_radius = network.root().radius_in;
  for (std::size_t a = 0; a < lines.outlets_mm.size(); ++a) {
    EXPECT_GT(distance(lines.outlets_mm[a], lines.inlet_mm), 2.0 * inlet_radius) << "outlet " << a;
    for (std::size_t b = a + 1; b < lines.outlets_mm.size(); ++b) {
      EXPECT_GT(distance(lines.outlets_mm[a], lines.outlets_mm[b]), 0.1) << "outlets " << a << ", " << b;
    }
  }
  const ThickSliceShape shape = thick_slice_shape(network);
  std::printf(
      "measured: %zu vessels, %zu terminals, root radius %.2f mm (widest %.2f), length %.1f mm; outlets at "
      "most %.2f mm from the liver; terminals shorter than 2 parent radii %zu (%.0f%%); most daughters %zu\n",
      network.vessels.size(), shape.n_terminals, max_radius(network.root()), widest, network.root().length,
      worst_outlet_d, shape.n_short, 100.0 * shape.short_share(), shape.most_daughters);
  expect_thick_slice_bounds(shape);
  fs::remove_all(out);
}

// The hepatic veins of the same label map (label 1), unclipped: they leave the liver into the vena
// cava, whose end is the widest opening. The surface is contoured by shape-based interpolation
// (SurfaceOptions::anisotropy_limit); voxel by voxel, 14 of 52 terminals were shorter than two parent
// radii (27%).
TEST_F(RealData, MsdHepaticVeinsOnThickSlicesKeepTheSpurBounds) {
  REQUIRE_REAL_DATA("msd_hepaticvessel_002");
  const fs::path dir = real_data() / "msd_hepaticvessel_002";
  const fs::path out = temp_folder("msd-hv");
  SegmentOptions options;
  options.input = {dir / "hepaticvessel_002_vsnet.nii.gz"};
  options.output = out;
  options.qc = false;
  options.structures = {parse_structure_argument("hepatic_veins=1", true)};
  run_segment(options);
  const TriangleMesh surface = read_centerline_surface(out / "hepatic_veins.stl", ImportOptions{});
  const CenterlineResult lines = compute_centerlines(surface, CenterlineOptions{}, "hepatic veins");
  const Network network =
      build_network(test::graph_paths(lines), LengthUnit::kMillimetre, GraphOptions{}, "hepatic veins")
          .network;
  double widest = 0.0;
  for (const Vessel& v : network.vessels) widest = std::max(widest, max_radius(v));
  const ThickSliceShape shape = thick_slice_shape(network);
  std::printf(
      "measured: hepatic veins: %zu vessels, %zu terminals, root radius %.2f mm (widest %.2f); terminals "
      "shorter than 2 parent radii %zu (%.0f%%); most daughters %zu\n",
      network.vessels.size(), shape.n_terminals, max_radius(network.root()), widest, shape.n_short,
      100.0 * shape.short_share(), shape.most_daughters);
  // The vena cava's end is the root, up to the radius estimate's spread (5%, as above).
  EXPECT_GE(max_radius(network.root()), 0.95 * widest);
  expect_thick_slice_bounds(shape);
  fs::remove_all(out);
}

TEST_F(RealData, PerfuseLeavesOutOutletsFarFromTheTissue) {
  // Tissue points on a 20 mm grid cube; one outlet inside, one 70 mm away (a splenic end).
  std::vector<Point3> tissue;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      for (int k = 0; k < 6; ++k) tissue.push_back({4.0 * i, 4.0 * j, 4.0 * k});
  TerminalSet network;
  network.name = "portal";
  network.file = "terminals.csv";
  network.terminals = {{1, {10.0, 8.0, 8.0}, 2.0, 10.0}, {2, {90.0, 8.0, 8.0}, 0.5, 9.0}};
  std::vector<TerminalSet> networks = {network};
  const std::vector<ExcludedOutlet> excluded = exclude_far_outlets(networks, tissue, "tissue.ply", 10.0);
  ASSERT_EQ(excluded.size(), 1U);
  EXPECT_EQ(excluded[0].vessel_id, 2);
  EXPECT_NEAR(excluded[0].distance_mm, 70.0, 1e-6);  // to the grid point (20, 8, 8)
  EXPECT_DOUBLE_EQ(excluded[0].q_mean_ml_s, 0.5);
  ASSERT_EQ(networks[0].terminals.size(), 1U);
  // All far: the network is in another frame, an error that names its file.
  std::vector<TerminalSet> far = {network};
  far[0].terminals = {network.terminals[1]};
  EXPECT_THROW(exclude_far_outlets(far, tissue, "tissue.ply", 10.0), Error);
}

// The centroid of the cells of `model_surface.vtp` with ModelFaceID `face`, in LPS mm (the file is in cm).
Point face_centroid_mm(vtkPolyData* polydata, int face) {
  vtkDataArray* ids = polydata->GetCellData()->GetArray("ModelFaceID");
  Point sum{0, 0, 0};
  double n = 0.0;
  for (vtkIdType c = 0; c < polydata->GetNumberOfCells(); ++c) {
    if (static_cast<int>(ids->GetTuple1(c)) != face) continue;
    double bounds[6];
    polydata->GetCell(c)->GetBounds(bounds);
    for (int a = 0; a < 3; ++a) sum[static_cast<std::size_t>(a)] += 0.5 * (bounds[2 * a] + bounds[2 * a + 1]);
    n += 1.0;
  }
  return {10.0 * sum[0] / n, 10.0 * sum[1] / n, 10.0 * sum[2] / n};
}

TEST_F(RealData, SimVascularAortaHasItsInletOnTheInletCapAndOneOutletPerIliacCap) {
  REQUIRE_REAL_DATA("simvascular_aorta_iliac");
  const fs::path dir = real_data() / "simvascular_aorta_iliac";
  auto reader = vtkSmartPointer<vtkXMLPolyDataReader>::New();
  reader->SetFileName((dir / "model_surface.vtp").c_str());
  reader->Update();
  const Point inlet_cap = face_centroid_mm(reader->GetOutput(), 3);
  const std::array<Point, 2> outlet_caps = {face_centroid_mm(reader->GetOutput(), 4),
                                            face_centroid_mm(reader->GetOutput(), 5)};
  ImportOptions import;
  import.unit = LengthUnit::kCentimetre;
  const TriangleMesh surface = read_centerline_surface(dir / "model_surface.vtp", import);
  const CenterlineResult lines = compute_centerlines(surface, CenterlineOptions{}, "aorta");
  // The flat caps are openings (centerlines/flat_caps.h): the lines start at the inlet cap's centre
  // and end at the outlet caps' centres. The reference centre here is the mean of the cap cells'
  // box centres, not the area centroid: 1 mm (0.08 of the aorta's radius, 0.2 of an iliac's).
  std::printf("measured: inlet %.2f mm from the inlet cap's centre; %zu outlets\n",
              distance(lines.inlet_mm, inlet_cap), lines.outlets_mm.size());
  EXPECT_LT(distance(lines.inlet_mm, inlet_cap), 1.0);
  ASSERT_EQ(lines.outlets_mm.size(), 2U);
  for (const Point& cap : outlet_caps) {
    const double nearest = std::min(distance(lines.outlets_mm[0], cap), distance(lines.outlets_mm[1], cap));
    std::printf("measured: an outlet %.2f mm from an iliac cap's centre\n", nearest);
    EXPECT_LT(nearest, 1.0);
  }
  const GraphResult graph =
      build_network(test::graph_paths(lines), LengthUnit::kMillimetre, GraphOptions{}, "aorta");
  EXPECT_EQ(graph.network.vessels.size(), 3U);
  // SimVascular's whitespace `time flow` file reads as an inflow (its last time, 0.588 s, wraps to the
  // first over a period of 0.62 s).
  const solver::InflowWaveform inflow = solver::read_inflow(dir / "inflow.flow", 0.62);
  EXPECT_NEAR(inflow(0.0), 1.8682, 1e-9);
  EXPECT_GT(inflow.mean(), 0.0);
}

TEST_F(RealData, AtlasPartsAreUnitedNotStitchedInsideOut) {
  REQUIRE_REAL_DATA("nac_liver_atlas_portal_vein");
  const fs::path dir = real_data() / "nac_liver_atlas_portal_vein";
  const std::vector<fs::path> parts = {dir / "MainPortalVein.vtk", dir / "LeftPortalVein_and_Branches.vtk",
                                       dir / "RightPortalVein_and_Branches.vtk"};
  const fs::path out = temp_folder("atlas");
  // Stitched along shared vertices, the crossing parts bound no single volume: refused, pointing to
  // --union.
  try {
    run_import(parts, out / "stitched.stl", ImportOptions{}, false);
    ADD_FAILURE() << "the stitched atlas must be refused";
  } catch (const Error& e) {
    EXPECT_NE(e.problem().find("--union"), std::string::npos) << e.problem();
  }
  // United on 0.5 mm voxels (coarser than the default 0.3 to keep the test short).
  constexpr double kVoxelMm = 0.5;
  const ImportResult united = run_import(parts, out / "union.stl", ImportOptions{}, false, kVoxelMm);
  double sum = 0.0, largest = 0.0;
  for (double v : united.parts_volume_mm3) {
    sum += v;
    largest = std::max(largest, v);
  }
  // Voxelised at h, a surface of area S gains or loses up to about S·h/2 of volume.
  const double slack = 0.5 * united.area_mm2 * kVoxelMm;
  std::printf("measured: union %.0f mm^3, parts %.0f mm^3 in all, largest %.0f mm^3, voxel slack %.0f mm^3\n",
              united.volume_mm3, sum, largest, slack);
  EXPECT_GT(united.volume_mm3, 0.0);
  EXPECT_LE(united.volume_mm3, sum + slack);
  EXPECT_GE(united.volume_mm3, largest - slack);
  const TriangleMesh surface = read_centerline_surface(out / "union.stl", ImportOptions{});
  const CenterlineResult lines = compute_centerlines(surface, CenterlineOptions{}, "atlas");
  const GraphResult graph =
      build_network(test::graph_paths(lines), LengthUnit::kMillimetre, GraphOptions{}, "atlas");
  std::printf("measured: atlas union: %zu centerlines, %zu vessels\n", lines.centerlines.size(),
              graph.network.vessels.size());
  EXPECT_GT(graph.network.vessels.size(), 3U);
  // The atlas' trunk ends in the stubs of the splenic and mesenteric veins, narrower than the wide
  // bulge where the parts meet, and no end has a trunk the lines share. The lines from that first
  // guess show the trunk, the widest vessel: the inlet moves to its end that faces the small side of
  // the tree (the stubs), which are left out and said to be, so that the root is the widest vessel.
  const auto warned = [&](const std::string& text) {
    return std::any_of(lines.warnings.begin(), lines.warnings.end(),
                       [&](const std::string& w) { return w.find(text) != std::string::npos; });
  };
  EXPECT_TRUE(warned("left out as the trunk's tributaries"));
  // A vessel shorter than three of its radii lies within a junction's bulge (here where the parts
  // overlap at the hilum), whose inscribed spheres are the junction's, wider than any vessel that
  // meets there; among the others the root is the widest. Before, the root was a 2.4 mm stub in that
  // bulge with 9 daughters.
  constexpr double kVesselRadii = 3.0;
  const Vessel& root = graph.network.vessels.front();
  EXPECT_FALSE(root.parent.has_value());
  EXPECT_GE(root.length, kVesselRadii * root.radius_in) << "the root is no trunk";
  EXPECT_LE(root.children.size(), 4U);
  for (const Vessel& v : graph.network.vessels) {
    if (v.length < kVesselRadii * v.radius_in) continue;
    EXPECT_LE(v.radius_in, root.radius_in) << "vessel " << v.id << " is wider than the root";
  }
  std::printf("measured: atlas root: radius %.2f mm, length %.1f mm, %zu daughters\n", root.radius_in,
              root.length, root.children.size());
  fs::remove_all(out);
  fs::remove_all(out);
}

}  // namespace
}  // namespace hepaflow
