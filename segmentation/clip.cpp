#include "segmentation/clip.h"

#include <itkConnectedComponentImageFilter.h>
#include <itkSignedMaurerDistanceMapImageFilter.h>
#include <vtkCleanPolyData.h>
#include <vtkClipPolyData.h>
#include <vtkDoubleArray.h>
#include <vtkPointData.h>
#include <vtkPolyDataConnectivityFilter.h>
#include <vtkTriangleFilter.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <utility>

#include "pipeline/error.h"
#include "segmentation/itk_bridge.h"
#include "segmentation/mesh_polydata.h"
#include "segmentation/threshold.h"

namespace hepaflow {
namespace {}  // namespace

double sample_trilinear(const Volume& field, const std::array<double, 3>& point_mm) {
  const ImageGeometry& g = field.geometry;
  const std::array<double, 3> index = g.index_from_physical(point_mm);
  std::array<std::size_t, 3> lo{};
  std::array<double, 3> w{};
  for (int a = 0; a < 3; ++a) {
    const double top = static_cast<double>(g.size[a] - 1);
    const double x = std::clamp(index[a], 0.0, top);
    const double base = std::min(std::floor(x), std::max(top - 1.0, 0.0));
    lo[a] = static_cast<std::size_t>(base);
    w[a] = g.size[a] > 1 ? x - base : 0.0;
  }
  double value = 0.0;
  for (int corner = 0; corner < 8; ++corner) {
    double weight = 1.0;
    std::array<std::size_t, 3> v{};
    for (int a = 0; a < 3; ++a) {
      const bool up = ((corner >> a) & 1) != 0;
      v[a] = std::min(lo[a] + (up ? 1 : 0), g.size[a] - 1);
      weight *= up ? w[a] : 1.0 - w[a];
    }
    if (weight != 0.0) value += weight * field.voxels[g.linear_idx(v[0], v[1], v[2])];
  }
  return value;
}

namespace {

// Keeps the connected components (6-connectivity, as threshold.h) of `mask` that hold a voxel of
// `anchor`.
void keep_components_touching(Mask& mask, const Mask& anchor) {
  using MaskItk = itk_bridge::ItkImage<std::uint8_t>;
  using LabelItk = itk_bridge::ItkImage<std::uint32_t>;
  auto components = itk::ConnectedComponentImageFilter<MaskItk, LabelItk>::New();
  components->SetInput(itk_bridge::wrap(mask));
  components->SetFullyConnected(false);
  components->Update();
  const std::uint32_t* labels = components->GetOutput()->GetBufferPointer();
  std::set<std::uint32_t> kept;
  for (std::size_t v = 0; v < mask.voxels.size(); ++v) {
    if (anchor.voxels[v] != 0 && labels[v] != 0) kept.insert(labels[v]);
  }
  for (std::size_t v = 0; v < mask.voxels.size(); ++v) {
    if (mask.voxels[v] != 0 && kept.count(labels[v]) == 0) mask.voxels[v] = 0;
  }
}

}  // namespace

Volume distance_to_mask_mm(const Mask& tissue) {
  using MaskItk = itk_bridge::ItkImage<std::uint8_t>;
  using FloatItk = itk_bridge::ItkImage<float>;
  auto filter = itk::SignedMaurerDistanceMapImageFilter<MaskItk, FloatItk>::New();
  filter->SetInput(itk_bridge::wrap(tissue));
  filter->SetUseImageSpacing(true);
  filter->SetSquaredDistance(false);
  filter->SetInsideIsPositive(false);
  filter->SetBackgroundValue(0);
  filter->Update();
  Volume distance = itk_bridge::copy_from<float>(filter->GetOutput());
  // Inside the tissue the signed distance is negative: everything inside is at distance 0.
  for (float& d : distance.voxels) d = std::max(d, 0.0F);
  return distance;
}

Mask mask_within(const Mask& mask, const Volume& distance, double limit_mm) {
  require(same_grid(mask.geometry, distance.geometry),
          "mask_within: the mask and the distance map differ in grid");
  Mask kept = mask;
  for (std::size_t v = 0; v < kept.voxels.size(); ++v) {
    if (distance.voxels[v] > limit_mm) kept.voxels[v] = 0;
  }
  return kept;
}

TriangleMesh clip_surface(const TriangleMesh& surface, const Volume& distance, double margin_mm,
                          const std::string& item) {
  vtkSmartPointer<vtkPolyData> polydata = to_polydata(surface);
  auto scalars = vtkSmartPointer<vtkDoubleArray>::New();
  scalars->SetNumberOfTuples(static_cast<vtkIdType>(surface.vertices_mm.size()));
  for (std::size_t v = 0; v < surface.vertices_mm.size(); ++v)
    scalars->SetValue(static_cast<vtkIdType>(v), sample_trilinear(distance, surface.vertices_mm[v]));
  polydata->GetPointData()->SetScalars(scalars);

  // Keep {distance ≤ margin}: vtkClipPolyData keeps values above the threshold unless InsideOut.
  auto clip = vtkSmartPointer<vtkClipPolyData>::New();
  clip->SetInputData(polydata);
  clip->SetValue(margin_mm);
  clip->InsideOutOn();
  auto triangles = vtkSmartPointer<vtkTriangleFilter>::New();
  triangles->SetInputConnection(clip->GetOutputPort());
  // The cut's new points on shared edges are merged, so that the cut is one loop per opening.
  auto clean = vtkSmartPointer<vtkCleanPolyData>::New();
  clean->SetInputConnection(triangles->GetOutputPort());
  clean->PointMergingOn();
  clean->SetTolerance(0.0);
  auto largest = vtkSmartPointer<vtkPolyDataConnectivityFilter>::New();
  largest->SetInputConnection(clean->GetOutputPort());
  largest->SetExtractionModeToLargestRegion();
  auto compact = vtkSmartPointer<vtkCleanPolyData>::New();
  compact->SetInputConnection(largest->GetOutputPort());
  compact->Update();
  vtkPolyData* out = compact->GetOutput();
  require(out->GetNumberOfPolys() > 0, "", item,
          "no part of the surface lies within " + std::to_string(margin_mm) + " mm of the clip's tissue");

  TriangleMesh mesh;
  mesh.vertices_mm.resize(static_cast<std::size_t>(out->GetNumberOfPoints()));
  for (vtkIdType p = 0; p < out->GetNumberOfPoints(); ++p)
    out->GetPoint(p, mesh.vertices_mm[static_cast<std::size_t>(p)].data());
  vtkCellArray* polys = out->GetPolys();
  polys->InitTraversal();
  vtkIdType n = 0;
  const vtkIdType* ids = nullptr;
  while (polys->GetNextCell(n, ids) != 0) {
    if (n != 3) continue;
    mesh.triangles.push_back({static_cast<int>(ids[0]), static_cast<int>(ids[1]), static_cast<int>(ids[2])});
  }
  return mesh;
}

std::size_t count_boundary_loops(const TriangleMesh& mesh) {
  // Boundary edges are those of one triangle; their vertices, joined along them, form the loops.
  std::map<std::pair<int, int>, int> edge_count;
  for (const auto& t : mesh.triangles) {
    for (int e = 0; e < 3; ++e) {
      const int a = t[static_cast<std::size_t>(e)], b = t[static_cast<std::size_t>((e + 1) % 3)];
      ++edge_count[{std::min(a, b), std::max(a, b)}];
    }
  }
  std::vector<int> parent(mesh.vertices_mm.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int v) {
    while (parent[static_cast<std::size_t>(v)] != v)
      v = parent[static_cast<std::size_t>(v)] =
          parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(v)])];
    return v;
  };
  std::set<int> boundary_vertices;
  for (const auto& [edge, count] : edge_count) {
    if (count != 1) continue;
    boundary_vertices.insert(edge.first);
    boundary_vertices.insert(edge.second);
    parent[static_cast<std::size_t>(find(edge.first))] = find(edge.second);
  }
  std::set<int> roots;
  for (int v : boundary_vertices) roots.insert(find(v));
  return roots.size();
}

ClippedStructure clip_structure(const Mask& mask, const Mask& tissue, const ClipSpec& clip,
                                const SurfaceOptions& surface_options, const std::string& item) {
  require(same_grid(mask.geometry, tissue.geometry), "", item,
          "is clipped to '" + clip.tissue + "', whose mask lies on another grid");
  const Volume distance = distance_to_mask_mm(tissue);
  ClippedStructure result;
  result.mask = mask_within(mask, distance, clip.margin_mm);
  require(count_voxels(result.mask) > 0, "", item,
          "no voxel lies within " + std::to_string(clip.margin_mm) + " mm of '" + clip.tissue +
              "': are the two from the same scan?");
  // The vessel tree of the organ is the largest part near it; pieces of other vessels that come
  // within the margin elsewhere (a loop of the splenic vein) are not its branches.
  keep_components_by_size(result.mask, true, 0);
  const auto& spacing = mask.geometry.spacing_mm;
  const double pad_mm = 3.0 * std::max({spacing[0], spacing[1], spacing[2]});
  Mask extended = mask_within(mask, distance, clip.margin_mm + pad_mm);
  keep_components_touching(extended, result.mask);
  result.surface =
      clip_surface(extract_surface(extended, surface_options, item), distance, clip.margin_mm, item);
  result.n_open_ends = count_boundary_loops(result.surface);
  return result;
}

}  // namespace hepaflow
