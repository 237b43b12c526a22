#include "segmentation/surface_repair.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/connected_components.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/repair_degeneracies.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/shape_predicates.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numeric>
#include <unordered_map>

#include "pipeline/error.h"
#include "pipeline/format.h"
#include "pipeline/progress.h"

namespace hepaflow {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Mesh = CGAL::Surface_mesh<Point>;
using Halfedge = Mesh::Halfedge_index;
using Face = Mesh::Face_index;
namespace PMP = CGAL::Polygon_mesh_processing;

using Vec3 = std::array<double, 3>;

std::string format_point(const Vec3& p) {
  char text[96];
  std::snprintf(text, sizeof text, "(%.6g, %.6g, %.6g)", p[0], p[1], p[2]);
  return text;
}

double bounding_box_diagonal(const std::vector<Vec3>& points) {
  if (points.empty()) return 0.0;
  Vec3 lo = points.front();
  Vec3 hi = points.front();
  for (const Vec3& p : points) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], p[k]);
      hi[k] = std::max(hi[k], p[k]);
    }
  }
  return std::hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
}

// Drops vertices no triangle uses and renumbers the rest in their original order.
void compact_vertices(TriangleMesh& mesh) {
  std::vector<int> new_idx(mesh.vertices_mm.size(), -1);
  for (const auto& t : mesh.triangles) {
    for (int v : t) new_idx[static_cast<std::size_t>(v)] = 0;
  }
  std::vector<Vec3> kept;
  for (std::size_t i = 0; i < new_idx.size(); ++i) {
    if (new_idx[i] < 0) continue;
    new_idx[i] = static_cast<int>(kept.size());
    kept.push_back(mesh.vertices_mm[i]);
  }
  for (auto& t : mesh.triangles) {
    for (int& v : t) v = new_idx[static_cast<std::size_t>(v)];
  }
  mesh.vertices_mm = std::move(kept);
}

std::uint64_t edge_key(int a, int b) {
  const auto lo = static_cast<std::uint64_t>(std::min(a, b));
  const auto hi = static_cast<std::uint64_t>(std::max(a, b));
  return (lo << 32U) | hi;
}

// A triangle's corners sorted by position, and whether its stored order is an even permutation of
// that: two triangles on the same three points are oriented alike exactly when their parities agree.
// Keyed by coordinates (not indices) because the repairs renumber vertices but never move them.
struct OrientationKey {
  std::array<Vec3, 3> corners;
  bool operator<(const OrientationKey& other) const { return corners < other.corners; }
};

std::pair<OrientationKey, bool> orientation_key(const Vec3& a, const Vec3& b, const Vec3& c) {
  std::array<Vec3, 3> corners{a, b, c};
  std::array<int, 3> order{0, 1, 2};
  std::sort(order.begin(), order.end(), [&](int i, int j) { return corners[i] < corners[j]; });
  // A permutation of three elements is even exactly when it is a rotation.
  const bool even = (order[1] == (order[0] + 1) % 3);
  return {OrientationKey{{corners[order[0]], corners[order[1]], corners[order[2]]}}, even};
}

// Vertices whose incident faces form more than one fan (pinch points): the link of the vertex
// (the opposite edges of its faces) has several connected pieces. Returns the first such vertex.
std::size_t count_nonmanifold_vertices(const TriangleMesh& mesh, int& first_vertex) {
  const std::size_t n_vertices = mesh.vertices_mm.size();
  // Faces around each vertex in compressed rows: offsets[v] .. offsets[v + 1].
  std::vector<std::size_t> offsets(n_vertices + 1, 0);
  for (const auto& t : mesh.triangles) {
    for (int v : t) ++offsets[static_cast<std::size_t>(v) + 1];
  }
  for (std::size_t v = 0; v < n_vertices; ++v) offsets[v + 1] += offsets[v];
  std::vector<std::pair<int, int>> link(offsets.back());
  std::vector<std::size_t> fill(offsets.begin(), offsets.end() - 1);
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k)
      link[fill[static_cast<std::size_t>(t[k])]++] = {t[(k + 1) % 3], t[(k + 2) % 3]};
  }
  std::size_t n_bad = 0;
  first_vertex = -1;
  // Union-find over the few link vertices of one vertex, reusing the buffers.
  std::vector<int> labels;
  std::vector<std::size_t> parent;
  for (std::size_t v = 0; v < n_vertices; ++v) {
    labels.clear();
    for (std::size_t i = offsets[v]; i < offsets[v + 1]; ++i) {
      labels.push_back(link[i].first);
      labels.push_back(link[i].second);
    }
    std::sort(labels.begin(), labels.end());
    labels.erase(std::unique(labels.begin(), labels.end()), labels.end());
    parent.resize(labels.size());
    std::iota(parent.begin(), parent.end(), std::size_t{0});
    const auto index_of = [&labels](int label) {
      return static_cast<std::size_t>(std::lower_bound(labels.begin(), labels.end(), label) - labels.begin());
    };
    const auto find = [&parent](std::size_t x) {
      while (parent[x] != x) x = parent[x] = parent[parent[x]];
      return x;
    };
    std::size_t n_pieces = labels.size();
    for (std::size_t i = offsets[v]; i < offsets[v + 1]; ++i) {
      const std::size_t a = find(index_of(link[i].first));
      const std::size_t b = find(index_of(link[i].second));
      if (a != b) {
        parent[a] = b;
        --n_pieces;
      }
    }
    if (n_pieces > 1 && n_bad++ == 0) first_vertex = static_cast<int>(v);
  }
  return n_bad;
}

struct BoundaryLoop {
  Halfedge start;
  std::size_t n_edges = 0;
  double perimeter_mm = 0.0;
};

std::vector<BoundaryLoop> boundary_loops(const Mesh& mesh) {
  std::vector<BoundaryLoop> loops;
  std::vector<bool> visited(mesh.number_of_halfedges() + mesh.number_of_removed_halfedges(), false);
  for (Halfedge h : mesh.halfedges()) {
    if (!mesh.is_border(h) || visited[h.idx()]) continue;
    BoundaryLoop loop;
    loop.start = h;
    Halfedge walk = h;
    do {
      visited[walk.idx()] = true;
      ++loop.n_edges;
      loop.perimeter_mm +=
          std::sqrt(CGAL::squared_distance(mesh.point(mesh.source(walk)), mesh.point(mesh.target(walk))));
      walk = mesh.next(walk);
    } while (walk != h);
    loops.push_back(loop);
  }
  return loops;
}

// Signed volume of each connected component about its own centroid: the sign tells whether an
// open tube (a vessel with cut ends) has outward normals, where CGAL's orientation needs a closed mesh.
std::size_t orient_open_components(Mesh& mesh) {
  auto component = mesh.add_property_map<Face, std::size_t>("f:component", 0).first;
  const std::size_t n_components = PMP::connected_components(mesh, component);
  std::vector<Vec3> centroid(n_components, Vec3{0, 0, 0});
  std::vector<double> n_corners(n_components, 0.0);
  for (Face f : mesh.faces()) {
    for (auto v : mesh.vertices_around_face(mesh.halfedge(f))) {
      const Point& p = mesh.point(v);
      for (int k = 0; k < 3; ++k) centroid[component[f]][k] += p[k];
      n_corners[component[f]] += 1.0;
    }
  }
  for (std::size_t c = 0; c < n_components; ++c) {
    for (int k = 0; k < 3; ++k) centroid[c][k] /= n_corners[c];
  }
  std::vector<double> volume(n_components, 0.0);
  for (Face f : mesh.faces()) {
    std::array<Vec3, 3> q{};
    int corner = 0;
    for (auto v : mesh.vertices_around_face(mesh.halfedge(f))) {
      const Point& p = mesh.point(v);
      for (int k = 0; k < 3; ++k) q[corner][k] = p[k] - centroid[component[f]][k];
      ++corner;
    }
    volume[component[f]] += (q[0][0] * (q[1][1] * q[2][2] - q[1][2] * q[2][1]) -
                             q[0][1] * (q[1][0] * q[2][2] - q[1][2] * q[2][0]) +
                             q[0][2] * (q[1][0] * q[2][1] - q[1][1] * q[2][0])) /
                            6.0;
  }
  std::vector<Face> to_reverse;
  for (Face f : mesh.faces()) {
    if (volume[component[f]] < 0.0) to_reverse.push_back(f);
  }
  if (!to_reverse.empty()) PMP::reverse_face_orientations(to_reverse, mesh);
  mesh.remove_property_map(component);
  return n_components;
}

// For every vertex, the lowest-index vertex at exactly its position (every STL corner is stored once
// per triangle). Found by sorting: no per-vertex allocation.
std::vector<int> first_at_same_position(const std::vector<Vec3>& vertices) {
  const std::size_t n_vertices = vertices.size();
  std::vector<int> order(n_vertices);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&vertices](int a, int b) {
    const Vec3& p = vertices[static_cast<std::size_t>(a)];
    const Vec3& q = vertices[static_cast<std::size_t>(b)];
    return p != q ? p < q : a < b;
  });
  std::vector<int> exact_of(n_vertices, -1);
  for (std::size_t i = 0; i < n_vertices; ++i) {
    const int v = order[i];
    if (i > 0 && vertices[static_cast<std::size_t>(order[i - 1])] == vertices[static_cast<std::size_t>(v)]) {
      exact_of[static_cast<std::size_t>(v)] = exact_of[static_cast<std::size_t>(order[i - 1])];
    } else {
      exact_of[static_cast<std::size_t>(v)] = v;
    }
  }
  return exact_of;
}

// The vertices that start a distinct position, in input order, so that merging stays greedy in file
// order.
std::vector<int> distinct_position_vertices(const std::vector<int>& exact_of) {
  std::vector<int> unique_idx;
  for (std::size_t v = 0; v < exact_of.size(); ++v) {
    if (exact_of[v] == static_cast<int>(v)) unique_idx.push_back(static_cast<int>(v));
  }
  return unique_idx;
}

// The vertices a merge keeps, and for each distinct-position vertex the index of the kept one it
// became.
struct KeptVertices {
  std::vector<Vec3> kept;
  std::vector<int> kept_of;  // per input vertex; -1 for a vertex repeating an earlier position
};

// Kept vertices in cells one tolerance wide, counted from the bounding box's corner, so that a vertex's
// partner lies in one of the 27 cells around it and cell coordinates stay small whatever the origin.
// Each cell holds a singly linked list of kept vertices (head per cell, next per kept vertex).
class MergeGrid {
  // The box's lowest corner (the origin for an empty mesh).
  static Vec3 lowest_corner(const std::vector<Vec3>& vertices) {
    Vec3 lo = vertices.empty() ? Vec3{0, 0, 0} : vertices.front();
    for (const Vec3& p : vertices) {
      for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], p[k]);
    }
    return lo;
  }

 public:
  using Cell = std::array<std::int64_t, 3>;

  MergeGrid(const std::vector<Vec3>& vertices, double tolerance_mm, std::size_t n_cells_expected)
      : tolerance_mm_(tolerance_mm), tolerance2_(tolerance_mm * tolerance_mm), lo_(lowest_corner(vertices)) {
    head_.reserve(n_cells_expected);
  }

  Cell cell_of(const Vec3& p) const {
    Cell cell{};
    for (int k = 0; k < 3; ++k)
      cell[k] = static_cast<std::int64_t>(std::floor((p[k] - lo_[k]) / tolerance_mm_));
    return cell;
  }

  // The first kept vertex within the tolerance of `p` (in `cell`), or -1.
  int find_within(const Vec3& p, const Cell& cell, const std::vector<Vec3>& kept) const {
    for (std::int64_t dx = -1; dx <= 1; ++dx) {
      for (std::int64_t dy = -1; dy <= 1; ++dy) {
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          const int found = find_in_cell(p, Cell{cell[0] + dx, cell[1] + dy, cell[2] + dz}, kept);
          if (found >= 0) return found;
        }
      }
    }
    return -1;
  }

  void insert(const Cell& cell, int kept_idx) {
    const auto [it, inserted] = head_.try_emplace(cell, kept_idx);
    next_.push_back(inserted ? -1 : it->second);
    it->second = kept_idx;
  }

 private:
  struct CellHash {
    std::size_t operator()(const Cell& c) const {
      return static_cast<std::size_t>(c[0] * 73856093LL ^ c[1] * 19349663LL ^ c[2] * 83492791LL);
    }
  };

  int find_in_cell(const Vec3& p, const Cell& cell, const std::vector<Vec3>& kept) const {
    const auto it = head_.find(cell);
    if (it == head_.end()) return -1;
    for (int candidate = it->second; candidate >= 0; candidate = next_[static_cast<std::size_t>(candidate)]) {
      const Vec3& q = kept[static_cast<std::size_t>(candidate)];
      const double d2 =
          (p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]);
      if (d2 <= tolerance2_) return candidate;
    }
    return -1;
  }

  double tolerance_mm_;
  double tolerance2_;
  Vec3 lo_{};
  std::unordered_map<Cell, int, CellHash> head_;
  std::vector<int> next_;
};

KeptVertices keep_every_position(const std::vector<Vec3>& vertices, const std::vector<int>& unique_idx) {
  KeptVertices out;
  out.kept_of.assign(vertices.size(), -1);
  for (int v : unique_idx) {
    out.kept_of[static_cast<std::size_t>(v)] = static_cast<int>(out.kept.size());
    out.kept.push_back(vertices[static_cast<std::size_t>(v)]);
  }
  return out;
}

// Greedy: each position joins the first kept vertex within the tolerance, else is kept itself.
KeptVertices merge_within_tolerance(const std::vector<Vec3>& vertices, const std::vector<int>& unique_idx,
                                    double tolerance_mm) {
  KeptVertices out;
  out.kept_of.assign(vertices.size(), -1);
  MergeGrid grid(vertices, tolerance_mm, unique_idx.size());
  for (int v : unique_idx) {
    const Vec3& p = vertices[static_cast<std::size_t>(v)];
    const MergeGrid::Cell cell = grid.cell_of(p);
    int found = grid.find_within(p, cell, out.kept);
    if (found < 0) {
      found = static_cast<int>(out.kept.size());
      out.kept.push_back(p);
      grid.insert(cell, found);
    }
    out.kept_of[static_cast<std::size_t>(v)] = found;
  }
  return out;
}

// The faces in file order without those that collapsed to an edge or a point and without repeats (in
// either orientation) of an earlier face; counts both in `report`.
void drop_degenerate_and_repeated_faces(TriangleMesh& mesh, ImportReport& report) {
  std::vector<std::pair<std::array<int, 3>, std::size_t>> sorted_faces;
  sorted_faces.reserve(mesh.triangles.size());
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    const auto& t = mesh.triangles[i];
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      ++report.n_degenerate_removed;
      continue;
    }
    std::array<int, 3> key = t;
    std::sort(key.begin(), key.end());
    sorted_faces.emplace_back(key, i);
  }
  std::sort(sorted_faces.begin(), sorted_faces.end());
  std::vector<bool> keep(mesh.triangles.size(), false);
  for (std::size_t i = 0; i < sorted_faces.size(); ++i) {
    if (i > 0 && sorted_faces[i].first == sorted_faces[i - 1].first) {
      ++report.n_duplicates_removed;
      continue;
    }
    keep[sorted_faces[i].second] = true;
  }
  std::vector<std::array<int, 3>> kept;
  kept.reserve(sorted_faces.size());
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    if (keep[i]) kept.push_back(mesh.triangles[i]);
  }
  mesh.triangles = std::move(kept);
  compact_vertices(mesh);
}

// An edge of three or more faces (two bodies sharing an edge, a fin) has no safe repair: an Error
// naming the edge with the most faces.
void refuse_nonmanifold_edges(const TriangleMesh& mesh, const std::filesystem::path& source,
                              const std::string& item) {
  std::vector<std::uint64_t> edges;
  edges.reserve(3 * mesh.triangles.size());
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) edges.push_back(edge_key(t[k], t[(k + 1) % 3]));
  }
  std::sort(edges.begin(), edges.end());
  std::size_t n_bad = 0;
  std::uint64_t worst_edge = 0;
  int worst_count = 0;
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    const int count = static_cast<int>(j - i);
    if (count > 2) {
      ++n_bad;
      if (count > worst_count) {
        worst_count = count;
        worst_edge = edges[i];
      }
    }
    i = j;
  }
  if (n_bad == 0) return;
  const int a = static_cast<int>(worst_edge >> 32U);
  const int b = static_cast<int>(worst_edge & 0xffffffffU);
  throw Error(source, item,
              "non-manifold: edge (" + std::to_string(a) + "," + std::to_string(b) + ") from " +
                  format_point(mesh.vertices_mm[static_cast<std::size_t>(a)]) + " to " +
                  format_point(mesh.vertices_mm[static_cast<std::size_t>(b)]) + " mm shared by " +
                  std::to_string(worst_count) + " faces" +
                  (n_bad > 1 ? " (" + std::to_string(n_bad) + " such edges)" : "") +
                  "; there is no safe repair: separate the bodies in the source tool");
}

// The orientation of every face, sorted by its corners, to count later which faces were reversed.
using OrientationTable = std::vector<std::pair<OrientationKey, bool>>;

OrientationTable face_orientations(const TriangleMesh& mesh) {
  OrientationTable orientations;
  orientations.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) {
    orientations.push_back(orientation_key(mesh.vertices_mm[static_cast<std::size_t>(t[0])],
                                           mesh.vertices_mm[static_cast<std::size_t>(t[1])],
                                           mesh.vertices_mm[static_cast<std::size_t>(t[2])]));
  }
  std::sort(orientations.begin(), orientations.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  return orientations;
}

// Whether the face (a, b, c) appears in `table` with the other orientation.
bool reversed_from(const OrientationTable& table, const Vec3& a, const Vec3& b, const Vec3& c) {
  const auto [key, even] = orientation_key(a, b, c);
  const auto found = std::lower_bound(
      table.begin(), table.end(), key,
      [](const std::pair<OrientationKey, bool>& entry, const OrientationKey& k) { return entry.first < k; });
  return found != table.end() && !(key < found->first) && found->second != even;
}

// Refused without repair: a vertex where separate sheets touch (repair would split it).
void refuse_pinches_unless_repair(const TriangleMesh& mesh, const ImportOptions& options,
                                  const std::filesystem::path& source, const std::string& item) {
  int pinch_vertex = -1;
  const std::size_t n_pinches = count_nonmanifold_vertices(mesh, pinch_vertex);
  if (n_pinches == 0 || options.repair) return;
  throw Error(source, item,
              "non-manifold: vertex " + std::to_string(pinch_vertex) + " at " +
                  format_point(mesh.vertices_mm[static_cast<std::size_t>(pinch_vertex)]) +
                  " mm joins separate sheets" +
                  (n_pinches > 1 ? " (" + std::to_string(n_pinches) + " such vertices)" : "") +
                  " (repair is off; repair would split it)");
}

// Consistent orientation per component (CGAL orient_polygon_soup, which splits non-manifold vertices),
// as a CGAL mesh.
Mesh orient_consistently(const TriangleMesh& mesh, const ImportOptions& options,
                         const std::filesystem::path& source, const std::string& item, ImportReport& report) {
  std::vector<Point> points;
  points.reserve(mesh.vertices_mm.size());
  for (const Vec3& p : mesh.vertices_mm) points.emplace_back(p[0], p[1], p[2]);
  std::vector<std::array<std::size_t, 3>> polygons;
  polygons.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) {
    polygons.push_back(
        {static_cast<std::size_t>(t[0]), static_cast<std::size_t>(t[1]), static_cast<std::size_t>(t[2])});
  }
  const std::size_t n_points_before = points.size();
  const bool orientable = PMP::orient_polygon_soup(points, polygons);
  report.n_nonmanifold_split = points.size() - n_points_before;
  if (!orientable && !options.repair) {
    throw Error(source, item,
                "not orientable: no consistent orientation of the faces exists (repair is off)");
  }
  if (report.n_nonmanifold_split > 0) {
    report.notes.push_back("split " + std::to_string(report.n_nonmanifold_split) +
                           " vertices where separate sheets touched (non-manifold vertices)");
  }
  Mesh surface;
  PMP::polygon_soup_to_polygon_mesh(points, polygons, surface);
  return surface;
}

// Zero-area faces (three distinct but collinear corners): CGAL collapses or flips them away.
void remove_zero_area_faces(Mesh& surface, const std::filesystem::path& source, const std::string& item,
                            ImportReport& report) {
  std::size_t n_zero_area = 0;
  for (Face f : surface.faces()) {
    if (PMP::is_degenerate_triangle_face(f, surface)) ++n_zero_area;
  }
  if (n_zero_area == 0) return;
  // Counted as found: CGAL removes a cap by flipping its long edge, which keeps the face count.
  const bool removed_all = PMP::remove_degenerate_faces(surface);
  require(
      removed_all, source, item,
      "could not remove " + std::to_string(n_zero_area) + " zero-area faces without breaking the surface");
  report.n_degenerate_removed += n_zero_area;
  surface.collect_garbage();
  // A surface of zero-area faces only (a flat or collapsed one) has nothing left to orient.
  require(
      surface.number_of_faces() > 0, source, item,
      "every face has zero area (" + std::to_string(n_zero_area) + " found): the surface encloses nothing");
}

// "3 holes, the largest with 12 boundary edges (perimeter 4.5 mm)", for the notes and errors.
std::string describe_holes(const std::vector<BoundaryLoop>& loops, const BoundaryLoop& largest) {
  const std::string holes = std::to_string(loops.size()) + (loops.size() == 1 ? " hole" : " holes");
  const std::string largest_text = std::string(loops.size() == 1 ? "with " : "the largest with ") +
                                   std::to_string(largest.n_edges) + " boundary edges (perimeter " +
                                   format_number(largest.perimeter_mm) + " mm)";
  const std::string separator = loops.size() == 1 ? " " : ", ";
  return holes + separator + largest_text;
}

void fill_all_holes(Mesh& surface, const std::vector<BoundaryLoop>& loops,
                    const std::filesystem::path& source, const std::string& item, ImportReport& report) {
  for (const BoundaryLoop& loop : loops) {
    std::vector<Face> patch;
    std::vector<Mesh::Vertex_index> added;
    PMP::triangulate_and_refine_hole(surface, loop.start, std::back_inserter(patch),
                                     std::back_inserter(added));
    require(!patch.empty(), source, item,
            "could not fill a hole with " + std::to_string(loop.n_edges) + " boundary edges");
    ++report.n_holes_filled;
  }
}

// Boundary loops: kept when `allow_open`, else filled when repair is on and the largest is no longer
// than max_hole_fraction × diagonal (a longer one is an opening), else refused.
void close_holes(Mesh& surface, const ImportOptions& options, bool allow_open, double diagonal_mm,
                 const std::filesystem::path& source, const std::string& item, ImportReport& report) {
  const std::vector<BoundaryLoop> loops = boundary_loops(surface);
  if (loops.empty()) return;
  const auto largest = std::max_element(
      loops.begin(), loops.end(),
      [](const BoundaryLoop& a, const BoundaryLoop& b) { return a.perimeter_mm < b.perimeter_mm; });
  const std::string holes = describe_holes(loops, *largest);
  const double max_perimeter_mm = options.max_hole_fraction * diagonal_mm;
  if (allow_open) {
    report.n_boundary_loops = loops.size();
    report.notes.push_back("open surface kept: " + holes);
  } else if (!options.repair) {
    throw Error(source, item, "not a closed surface: " + holes + " (repair is off)");
  } else if (largest->perimeter_mm > max_perimeter_mm) {
    throw Error(source, item,
                "not a closed surface: " + holes + "; repair fills holes up to " +
                    format_number(max_perimeter_mm) + " mm (" + format_number(options.max_hole_fraction) +
                    " of the bounding-box diagonal), so this looks like an opening: close it in the "
                    "source tool or allow an open surface");
  } else {
    fill_all_holes(surface, loops, source, item, report);
    report.notes.push_back("filled " + holes);
  }
}

// Outward normals: CGAL's orientation for a closed surface (nested shells alternate), the signed volume
// about each component's centroid for an open one, and for a closed one whose faces cross, which
// orient_to_bound_a_volume does not accept (its inside is ambiguous; CGAL asserts on it).
void orient_outward(Mesh& surface, ImportReport& report) {
  if (CGAL::is_closed(surface) && report.n_self_intersections == 0) {
    PMP::orient_to_bound_a_volume(surface);
    auto component = surface.add_property_map<Face, std::size_t>("f:component", 0).first;
    report.n_components = PMP::connected_components(surface, component);
    surface.remove_property_map(component);
  } else {
    report.n_components = orient_open_components(surface);
  }
  surface.collect_garbage();
}

// Crossing faces are not repaired (that would need a union of the parts) but are worth a warning:
// overlapping parts or folds make the inside ambiguous for centerline extraction.
void warn_of_self_intersections(const Mesh& surface, ImportReport& report) {
  std::vector<std::pair<Face, Face>> crossing;
  PMP::self_intersections(surface, std::back_inserter(crossing));
  report.n_self_intersections = crossing.size();
  if (!crossing.empty()) {
    report.notes.push_back("warning: " + std::to_string(crossing.size()) +
                           " pairs of faces intersect (overlapping parts or a folded surface); the enclosed "
                           "volume there is ambiguous");
  }
}

// The CGAL mesh as a TriangleMesh, counting in `report` the faces whose orientation differs from the
// input's.
TriangleMesh to_triangle_mesh(const Mesh& surface, const OrientationTable& input_orientation,
                              const std::filesystem::path& source, const std::string& item,
                              ImportReport& report) {
  TriangleMesh result;
  result.vertices_mm.reserve(surface.number_of_vertices());
  for (auto v : surface.vertices()) {
    const Point& p = surface.point(v);
    result.vertices_mm.push_back({p.x(), p.y(), p.z()});
  }
  result.triangles.reserve(surface.number_of_faces());
  for (Face f : surface.faces()) {
    std::array<int, 3> t{};
    int corner = 0;
    for (auto v : surface.vertices_around_face(surface.halfedge(f))) {
      require(corner < 3, source, item, "a hole was filled with a non-triangular face");
      t[corner++] = static_cast<int>(v.idx());
    }
    result.triangles.push_back(t);
    if (reversed_from(input_orientation, result.vertices_mm[static_cast<std::size_t>(t[0])],
                      result.vertices_mm[static_cast<std::size_t>(t[1])],
                      result.vertices_mm[static_cast<std::size_t>(t[2])]))
      ++report.n_faces_flipped;
  }
  compact_vertices(result);
  return result;
}

}  // namespace

std::size_t merge_close_vertices(TriangleMesh& mesh, double tolerance_mm) {
  const std::size_t n_vertices = mesh.vertices_mm.size();
  // Identical positions first: that leaves the tolerance pass a sixth of the points.
  const std::vector<int> exact_of = first_at_same_position(mesh.vertices_mm);
  const std::vector<int> unique_idx = distinct_position_vertices(exact_of);
  KeptVertices merged = tolerance_mm <= 0.0
                            ? keep_every_position(mesh.vertices_mm, unique_idx)
                            : merge_within_tolerance(mesh.vertices_mm, unique_idx, tolerance_mm);
  std::vector<int> representative(n_vertices, -1);
  for (std::size_t v = 0; v < n_vertices; ++v) {
    representative[v] = merged.kept_of[static_cast<std::size_t>(exact_of[v])];
  }
  for (auto& t : mesh.triangles) {
    for (int& v : t) v = representative[static_cast<std::size_t>(v)];
  }
  const std::size_t n_merged = n_vertices - merged.kept.size();
  mesh.vertices_mm = std::move(merged.kept);
  compact_vertices(mesh);
  return n_merged;
}

TriangleMesh repair_surface(const TriangleMesh& soup, const ImportOptions& options, bool allow_open,
                            const std::filesystem::path& source, ImportReport& report) {
  Progress progress("import", 6);  // one step per stage below
  const std::string item = "surface";
  TriangleMesh mesh = soup;
  const double diagonal_mm = bounding_box_diagonal(mesh.vertices_mm);
  require(diagonal_mm > 0.0, source, item, "all vertices coincide (no extent)");

  report.n_vertices_merged = merge_close_vertices(mesh, options.merge_tolerance * diagonal_mm);
  progress.advance();

  drop_degenerate_and_repeated_faces(mesh, report);
  require(!mesh.triangles.empty(), source, item, "no non-degenerate triangles");
  refuse_nonmanifold_edges(mesh, source, item);
  progress.advance();

  const OrientationTable input_orientation = face_orientations(mesh);
  refuse_pinches_unless_repair(mesh, options, source, item);
  Mesh surface = orient_consistently(mesh, options, source, item, report);
  progress.advance();

  remove_zero_area_faces(surface, source, item, report);
  progress.advance();

  close_holes(surface, options, allow_open, diagonal_mm, source, item, report);
  progress.advance();

  warn_of_self_intersections(surface, report);
  orient_outward(surface, report);
  progress.advance();

  TriangleMesh result = to_triangle_mesh(surface, input_orientation, source, item, report);
  if (report.n_faces_flipped > 0) {
    report.notes.push_back("reversed " + std::to_string(report.n_faces_flipped) +
                           " faces to orient the surface outward");
  }
  return result;
}

void require_vessel_scale(const TriangleMesh& mesh, const std::filesystem::path& file) {
  if (mesh.vertices_mm.empty()) return;
  Vec3 lo = mesh.vertices_mm.front(), hi = lo;
  for (std::size_t v = 0; v < mesh.vertices_mm.size(); ++v) {
    const Vec3& p = mesh.vertices_mm[v];
    for (int a = 0; a < 3; ++a) {
      if (!(std::abs(p[static_cast<std::size_t>(a)]) <= kMaxCoordinateMm)) {
        throw Error(file, "vertex " + std::to_string(v),
                    "lies at " + format_point(p) + " mm, beyond " + format_number(kMaxCoordinateMm) +
                        " mm of the origin (or not a number): not a vessel surface in mm (wrong --units?)");
      }
      lo[static_cast<std::size_t>(a)] =
          std::min(lo[static_cast<std::size_t>(a)], p[static_cast<std::size_t>(a)]);
      hi[static_cast<std::size_t>(a)] =
          std::max(hi[static_cast<std::size_t>(a)], p[static_cast<std::size_t>(a)]);
    }
  }
  for (int a = 0; a < 3; ++a) {
    const double extent = hi[static_cast<std::size_t>(a)] - lo[static_cast<std::size_t>(a)];
    require(extent <= kMaxExtentMm, file, "surface",
            "spans " + format_number(extent) + " mm along axis " + std::to_string(a) + ", more than " +
                format_number(kMaxExtentMm) + " mm: not a vessel surface in mm (wrong --units?)");
  }
}

}  // namespace hepaflow
