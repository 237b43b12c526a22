// Reading surfaces (assimp for STL/OBJ/PLY/OFF, VTK for .vtk/.vtp), the frame and unit each file
// declares, and writing STL/VTP. The clean-up itself is in surface_repair.cpp.
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <vtkCellArray.h>
#include <vtkIdList.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#include <vtkTriangleFilter.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <optional>
#include <regex>
#include <sstream>

#include "pipeline/atomic_file.h"
#include "pipeline/declared_counts.h"
#include "pipeline/error.h"
#include "pipeline/format.h"
#include "pipeline/options.h"
#include "pipeline/vtk_files.h"
#include "segmentation/mesh_polydata.h"
#include "segmentation/surface.h"
#include "segmentation/surface_repair.h"

namespace hepaflow {
namespace {

using Vec3 = std::array<double, 3>;

std::string lower_extension(const std::filesystem::path& file) {
  std::string extension = file.extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return extension;
}

bool is_assimp_format(const std::string& extension) {
  return extension == ".stl" || extension == ".obj" || extension == ".ply" || extension == ".off";
}

bool is_vtk_format(const std::string& extension) { return extension == ".vtk" || extension == ".vtp"; }

// The first `n_bytes` of a file (fewer if it is shorter).
std::string file_head(const std::filesystem::path& file, std::size_t n_bytes) {
  std::ifstream in(file, std::ios::binary);
  std::string head(n_bytes, '\0');
  in.read(head.data(), static_cast<std::streamsize>(n_bytes));
  head.resize(static_cast<std::size_t>(in.gcount()));
  return head;
}

// "RAS" or "LPS" when `text` carries 3D Slicer's coordinate-system tag.
std::optional<std::string> space_tag(const std::string& text) {
  static const std::regex kTag(R"(SPACE\s*=\s*(RAS|LPS))", std::regex::icase);
  std::smatch match;
  if (!std::regex_search(text, match, kTag)) return std::nullopt;
  std::string space = match[1].str();
  for (char& c : space) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return space;
}

// Where each format keeps 3D Slicer's "SPACE=..." (Slicer ≥ 4.11 writes it): the 80-byte STL header
// (or "solid" line), OBJ/OFF comment lines, PLY header comments, the second line of a legacy VTK file.
std::optional<std::string> declared_space_in_header(const std::filesystem::path& file,
                                                    const std::string& extension) {
  const std::string head = file_head(file, std::size_t{64} * 1024);
  if (extension == ".stl") {
    std::string header = head.substr(0, 80);
    header.resize(std::min(header.size(), header.find('\n')));
    return space_tag(header);
  }
  const std::vector<std::string> lines = split_lines(head);
  if (extension == ".vtk") return lines.size() > 1 ? space_tag(lines[1]) : std::nullopt;
  for (const std::string& line : lines) {
    if (extension == ".ply") {
      if (line.rfind("end_header", 0) == 0) break;
      if (line.rfind("comment", 0) == 0 || line.rfind("obj_info", 0) == 0) {
        if (auto space = space_tag(line)) return space;
      }
    } else if (!line.empty() && line[0] == '#') {
      if (auto space = space_tag(line)) return space;
    }
  }
  return std::nullopt;
}

struct RawSurface {
  TriangleMesh mesh;  // in the file's own frame and unit
  std::size_t n_parts = 0;
  std::optional<std::string> space;  // frame the file declares
  std::optional<LengthUnit> unit;    // unit the file declares
};

// Appends the triangles of `node` and its children, with their accumulated transforms (OBJ groups
// and PLY/STL files have identity transforms, but formats with a scene graph may not).
void append_node(const aiScene& scene, const aiNode& node, const aiMatrix4x4& parent_from_node_parent,
                 RawSurface& raw) {
  const aiMatrix4x4 file_from_node = parent_from_node_parent * node.mTransformation;
  for (unsigned m = 0; m < node.mNumMeshes; ++m) {
    const aiMesh* part = scene.mMeshes[node.mMeshes[m]];
    if (part == nullptr || (part->mPrimitiveTypes & aiPrimitiveType_TRIANGLE) == 0) continue;
    const int offset = static_cast<int>(raw.mesh.vertices_mm.size());
    for (unsigned i = 0; i < part->mNumVertices; ++i) {
      const aiVector3D p = file_from_node * part->mVertices[i];
      raw.mesh.vertices_mm.push_back({p.x, p.y, p.z});
    }
    for (unsigned f = 0; f < part->mNumFaces; ++f) {
      const aiFace& face = part->mFaces[f];
      if (face.mNumIndices != 3) continue;
      raw.mesh.triangles.push_back({offset + static_cast<int>(face.mIndices[0]),
                                    offset + static_cast<int>(face.mIndices[1]),
                                    offset + static_cast<int>(face.mIndices[2])});
    }
    ++raw.n_parts;
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c)
    append_node(scene, *node.mChildren[c], file_from_node, raw);
}

RawSurface read_with_assimp(const std::filesystem::path& file, const std::string& extension) {
  if (extension == ".ply") check_ply_element_counts(file);
  Assimp::Importer importer;
  // Points and lines (OBJ "l", PLY edges) are not surface; drop them rather than fail on them.
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  // No JoinIdenticalVertices: it merges only corners equal in every attribute (an STL corner carries
  // its facet's normal) and costs more than the merge by position done in repair_surface.
  const aiScene* scene = importer.ReadFile(file.string(), aiProcess_Triangulate | aiProcess_SortByPType);
  if (scene == nullptr) {
    throw Error(file, "", std::string("not a readable surface file: ") + importer.GetErrorString());
  }
  RawSurface raw;
  raw.space = declared_space_in_header(file, extension);
  if (scene->mRootNode != nullptr) append_node(*scene, *scene->mRootNode, aiMatrix4x4(), raw);
  return raw;
}

// VTK prints its own multi-line reports of a corrupt file to stderr; the Error that follows says it
// in one line, so the reports are silenced while reading (and the previous setting restored).
class QuietVtk {
 public:
  QuietVtk() : previous_(vtkObject::GetGlobalWarningDisplay()) { vtkObject::GlobalWarningDisplayOff(); }
  ~QuietVtk() { vtkObject::SetGlobalWarningDisplay(previous_); }
  QuietVtk(const QuietVtk&) = delete;
  QuietVtk& operator=(const QuietVtk&) = delete;

 private:
  int previous_;
};

RawSurface read_with_vtk(const std::filesystem::path& file, const std::string& extension) {
  vtkSmartPointer<vtkPolyData> polydata;
  {
    const QuietVtk quiet;
    polydata = read_polydata(file);
  }
  RawSurface raw;
  if (extension == ".vtp") {
    const std::string space = field_data_string(polydata, "SPACE");
    if (!space.empty()) raw.space = space_tag("SPACE=" + space);
    const std::string unit = field_data_string(polydata, "LengthUnit");
    if (!unit.empty()) {
      bool known = false;
      for (const auto& [value, name] : enum_names(LengthUnit{})) {
        if (unit == name) {
          raw.unit = value;
          known = true;
        }
      }
      require(known, file, "field data LengthUnit", "unknown unit '" + unit + "' (expected mm, cm or m)");
    }
  } else {
    raw.space = declared_space_in_header(file, extension);
  }
  // Polygons and triangle strips become triangles; vertices and lines are not surface.
  auto triangulate = vtkSmartPointer<vtkTriangleFilter>::New();
  triangulate->SetInputData(polydata);
  triangulate->PassVertsOff();
  triangulate->PassLinesOff();
  triangulate->Update();
  vtkPolyData* triangles = triangulate->GetOutput();
  vtkPoints* points = triangles->GetPoints();
  require(points != nullptr, file, "", "no points");
  for (vtkIdType i = 0; i < points->GetNumberOfPoints(); ++i) {
    Vec3 p{};
    points->GetPoint(i, p.data());
    raw.mesh.vertices_mm.push_back(p);
  }
  vtkCellArray* polys = triangles->GetPolys();
  auto ids = vtkSmartPointer<vtkIdList>::New();
  for (polys->InitTraversal(); polys->GetNextCell(ids) != 0;) {
    if (ids->GetNumberOfIds() != 3) continue;
    raw.mesh.triangles.push_back(
        {static_cast<int>(ids->GetId(0)), static_cast<int>(ids->GetId(1)), static_cast<int>(ids->GetId(2))});
  }
  raw.n_parts = 1;
  return raw;
}

RawSurface read_raw_surface(const std::filesystem::path& file) {
  std::error_code error;
  if (!std::filesystem::exists(file, error)) throw Error(file, "", "no such file");
  if (std::filesystem::is_directory(file, error)) {
    throw Error(file, "", "is a folder; name the surface file(s) in it (e.g. MESHES_VTK/portalvein.vtk)");
  }
  const std::string extension = lower_extension(file);
  if (!is_assimp_format(extension) && !is_vtk_format(extension)) {
    throw Error(file, "",
                "unknown surface format '" + extension + "' (expected .stl, .obj, .ply, .off, .vtk or .vtp)");
  }
  if (std::filesystem::file_size(file, error) == 0) throw Error(file, "", "empty file");
  RawSurface raw =
      is_assimp_format(extension) ? read_with_assimp(file, extension) : read_with_vtk(file, extension);
  require(!raw.mesh.triangles.empty(), file, "", "no triangles (the file holds no surface)");
  for (std::size_t i = 0; i < raw.mesh.vertices_mm.size(); ++i) {
    const Vec3& p = raw.mesh.vertices_mm[i];
    require(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]), file,
            "vertex " + std::to_string(i), "non-finite coordinate");
  }
  for (const auto& t : raw.mesh.triangles) {
    for (int v : t) {
      require(v >= 0 && static_cast<std::size_t>(v) < raw.mesh.vertices_mm.size(), file, "triangle",
              "vertex index " + std::to_string(v) + " out of range");
    }
  }
  return raw;
}

// Converts a raw surface to LPS mm, honouring what the file declares over the options.
void to_lps_mm(RawSurface& raw, const std::filesystem::path& file, const ImportOptions& options,
               std::vector<std::string>& notes) {
  bool ras = options.ras;
  if (raw.space) {
    const bool declared_ras = *raw.space == "RAS";
    std::string note = file.string() + " declares SPACE=" + *raw.space;
    if (declared_ras) {
      note += ": converted RAS to LPS (x and y negated)";
    } else {
      note += ": no conversion";
    }
    if (declared_ras != ras)
      note += options.ras ? " (the --ras option is overridden)" : " (without the --ras option)";
    notes.push_back(note);
    ras = declared_ras;
  }
  LengthUnit unit = options.unit;
  if (raw.unit) {
    if (*raw.unit != unit) {
      notes.push_back(file.string() + " declares LengthUnit=" + length_unit_name(*raw.unit) +
                      ", which overrides the units option (" + length_unit_name(unit) + ")");
    }
    unit = *raw.unit;
  }
  const double mm_per_unit = metres_per(unit) * 1000.0;
  const double sign = ras ? -1.0 : 1.0;
  for (Vec3& p : raw.mesh.vertices_mm) {
    p[0] *= sign * mm_per_unit;
    p[1] *= sign * mm_per_unit;
    p[2] *= mm_per_unit;
  }
}

Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

void check_mesh_indices(const std::filesystem::path& file, const TriangleMesh& mesh) {
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (int v : mesh.triangles[t]) {
      require(v >= 0 && static_cast<std::size_t>(v) < mesh.vertices_mm.size(), file,
              "triangle " + std::to_string(t), "vertex index " + std::to_string(v) + " out of range");
    }
  }
}

template <class T>
void put_little_endian(std::ostream& out, T value) {
  static_assert(std::endian::native == std::endian::little, "binary STL writer assumes a little-endian host");
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  out.write(bytes, sizeof(T));
}

}  // namespace

void ImportOptions::check() const {
  require_option(std::isfinite(merge_tolerance) && merge_tolerance >= 0.0 && merge_tolerance <= 1e-3,
                 "merge_tolerance", "must be in [0, 1e-3] (a fraction of the bounding-box diagonal)");
  require_option(std::isfinite(max_hole_fraction) && max_hole_fraction >= 0.0 && max_hole_fraction <= 10.0,
                 "max_hole_fraction", "must be in [0, 10] (a fraction of the bounding-box diagonal)");
}

TriangleMesh import_surfaces(const std::vector<std::filesystem::path>& files, const ImportOptions& options,
                             bool allow_open, ImportReport* report) {
  options.check();
  require(!files.empty(), "import: no surface files given");
  ImportReport local_report;
  ImportReport& out = report != nullptr ? *report : local_report;
  out = ImportReport{};
  TriangleMesh soup;
  std::string source_name;
  for (const std::filesystem::path& file : files) {
    RawSurface raw = read_raw_surface(file);
    to_lps_mm(raw, file, options, out.notes);
    require_vessel_scale(raw.mesh, file);
    out.n_parts += raw.n_parts;
    out.n_input_vertices += raw.mesh.vertices_mm.size();
    out.n_input_triangles += raw.mesh.triangles.size();
    const int offset = static_cast<int>(soup.vertices_mm.size());
    soup.vertices_mm.insert(soup.vertices_mm.end(), raw.mesh.vertices_mm.begin(), raw.mesh.vertices_mm.end());
    for (const auto& t : raw.mesh.triangles)
      soup.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
    source_name += (source_name.empty() ? "" : ", ") + file.string();
  }
  const std::size_t n_notes_before = out.notes.size();
  TriangleMesh mesh = repair_surface(soup, options, allow_open, source_name, out);
  for (std::size_t i = 0; i < out.notes.size(); ++i) {
    const std::string prefix = i < n_notes_before ? "" : source_name + ": ";
    std::fprintf(stderr, "import: %s%s\n", prefix.c_str(), out.notes[i].c_str());
  }
  return mesh;
}

TriangleMesh import_surface(const std::filesystem::path& file, const ImportOptions& options,
                            bool allow_open) {
  return import_surfaces({file}, options, allow_open, nullptr);
}

double signed_volume_mm3(const TriangleMesh& mesh) {
  double volume = 0.0;
  for (const auto& t : mesh.triangles) {
    const Vec3& a = mesh.vertices_mm[static_cast<std::size_t>(t[0])];
    const Vec3& b = mesh.vertices_mm[static_cast<std::size_t>(t[1])];
    const Vec3& c = mesh.vertices_mm[static_cast<std::size_t>(t[2])];
    volume += dot(a, cross(b, c)) / 6.0;
  }
  return volume;
}

double surface_area_mm2(const TriangleMesh& mesh) {
  double area = 0.0;
  for (const auto& t : mesh.triangles) {
    const Vec3& a = mesh.vertices_mm[static_cast<std::size_t>(t[0])];
    const Vec3 n = cross(sub(mesh.vertices_mm[static_cast<std::size_t>(t[1])], a),
                         sub(mesh.vertices_mm[static_cast<std::size_t>(t[2])], a));
    area += 0.5 * std::sqrt(dot(n, n));
  }
  return area;
}

void require_enclosed_volume(const TriangleMesh& mesh, const std::filesystem::path& file) {
  const double volume = std::abs(signed_volume_mm3(mesh));
  const double area = surface_area_mm2(mesh);
  require(volume > 1e-6 * std::pow(area, 1.5), file, "surface",
          "encloses no volume (" + format_number(volume) + " mm^3 within " + format_number(area) +
              " mm^2 of surface): it is flat or degenerate, no vessel lumen");
}

void write_stl(const std::filesystem::path& file, const TriangleMesh& mesh) {
  check_mesh_indices(file, mesh);
  write_stream_atomically(
      file,
      [&mesh](std::ostream& out) {
        // 3D Slicer reads the frame from this tag; the rest is for people.
        char header[80] = {};
        std::snprintf(header, sizeof header, "hepaflow binary STL, units mm, SPACE=LPS");
        out.write(header, sizeof header);
        put_little_endian(out, static_cast<std::uint32_t>(mesh.triangles.size()));
        for (const auto& t : mesh.triangles) {
          const Vec3& a = mesh.vertices_mm[static_cast<std::size_t>(t[0])];
          const Vec3& b = mesh.vertices_mm[static_cast<std::size_t>(t[1])];
          const Vec3& c = mesh.vertices_mm[static_cast<std::size_t>(t[2])];
          Vec3 n = cross(sub(b, a), sub(c, a));
          const double length = std::sqrt(dot(n, n));
          for (double& x : n) x = length > 0.0 ? x / length : 0.0;
          for (const Vec3* v : std::initializer_list<const Vec3*>{&n, &a, &b, &c}) {
            for (double x : *v) put_little_endian(out, static_cast<float>(x));
          }
          put_little_endian(out, std::uint16_t{0});
        }
      },
      true);
}

void write_surface(const std::filesystem::path& file, const TriangleMesh& mesh) {
  const std::string extension = lower_extension(file);
  if (extension == ".stl") return write_stl(file, mesh);
  require(extension == ".vtp", file, "", "unknown output format '" + extension + "' (expected .stl or .vtp)");
  check_mesh_indices(file, mesh);
  write_vtp(file, to_polydata(mesh), "mm");
}

}  // namespace hepaflow
