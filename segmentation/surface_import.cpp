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
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <sstream>
#include <string_view>

#include "pipeline/atomic_file.h"
#include "pipeline/error.h"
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

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(line);
  }
  return lines;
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

// --- PLY element counts ------------------------------------------------------------------------
// assimp reads a PLY whose header declares more vertices or faces than its body holds without a
// word (the missing ones come out as copies of others), so the body is first walked against the
// header: every element instance must be complete, ASCII or binary.

struct PlyProperty {
  std::size_t value_bytes = 0;       // a scalar's size, or a list item's size
  std::size_t list_count_bytes = 0;  // the size of a list's length; 0 for a scalar
};

struct PlyElement {
  std::string name;
  std::uint64_t n_declared = 0;
  std::vector<PlyProperty> properties;
};

struct PlyLayout {
  std::string format;  // ascii, binary_little_endian or binary_big_endian
  std::vector<PlyElement> elements;
  std::size_t body_offset = 0;  // first byte after the end_header line
};

std::size_t ply_type_bytes(const std::string& type) {
  static const std::map<std::string, std::size_t> kBytes = {
      {"char", 1},  {"uchar", 1},   {"int8", 1},   {"uint8", 1},  {"short", 2}, {"ushort", 2},
      {"int16", 2}, {"uint16", 2},  {"int", 4},    {"uint", 4},   {"int32", 4}, {"uint32", 4},
      {"float", 4}, {"float32", 4}, {"double", 8}, {"float64", 8}};
  const auto it = kBytes.find(type);
  return it == kBytes.end() ? 0 : it->second;
}

// The header's elements, or none when the header is not one this walk understands (assimp then
// judges the file itself).
std::optional<PlyLayout> parse_ply_header(const std::string& bytes) {
  PlyLayout layout;
  std::size_t line_start = 0;
  while (line_start < bytes.size()) {
    const std::size_t line_end = bytes.find('\n', line_start);
    if (line_end == std::string::npos) return std::nullopt;
    std::string text = bytes.substr(line_start, line_end - line_start);
    if (!text.empty() && text.back() == '\r') text.pop_back();
    std::istringstream line(text);
    line_start = line_end + 1;
    std::string keyword;
    line >> keyword;
    if (keyword == "end_header") {
      layout.body_offset = line_start;
      return layout.format.empty() ? std::nullopt : std::optional<PlyLayout>(layout);
    }
    if (keyword == "format") {
      line >> layout.format;
    } else if (keyword == "element") {
      PlyElement element;
      if (!(line >> element.name >> element.n_declared)) return std::nullopt;
      layout.elements.push_back(element);
    } else if (keyword == "property") {
      std::string type;
      line >> type;
      PlyProperty property;
      if (type == "list") {
        std::string count_type, item_type;
        line >> count_type >> item_type;
        property.list_count_bytes = ply_type_bytes(count_type);
        property.value_bytes = ply_type_bytes(item_type);
        if (property.list_count_bytes == 0) return std::nullopt;
      } else {
        property.value_bytes = ply_type_bytes(type);
      }
      if (property.value_bytes == 0 || layout.elements.empty()) return std::nullopt;
      layout.elements.back().properties.push_back(property);
    }
  }
  return std::nullopt;
}

// Reads element instances from an ASCII body: one token per scalar, a length then that many tokens
// per list.
class PlyAsciiBody {
 public:
  PlyAsciiBody(const std::string& bytes, std::size_t offset) : bytes_(bytes), position_(offset) {}

  bool read_instance(const std::filesystem::path& file, const PlyElement& element,
                     std::uint64_t instance_idx) {
    for (const PlyProperty& property : element.properties) {
      std::string_view token;
      if (!next_token(token)) return false;
      if (property.list_count_bytes == 0) continue;
      std::uint64_t n_items = 0;
      const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), n_items);
      require(error == std::errc() && end == token.data() + token.size(), file,
              "element " + element.name + " " + std::to_string(instance_idx),
              "list length '" + std::string(token) + "' is not a non-negative integer");
      for (std::uint64_t item_idx = 0; item_idx < n_items; ++item_idx) {
        if (!next_token(token)) return false;
      }
    }
    return true;
  }

 private:
  bool next_token(std::string_view& token) {
    const auto is_space = [](char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; };
    while (position_ < bytes_.size() && is_space(bytes_[position_])) ++position_;
    if (position_ == bytes_.size()) return false;
    const std::size_t start = position_;
    while (position_ < bytes_.size() && !is_space(bytes_[position_])) ++position_;
    token = std::string_view(bytes_).substr(start, position_ - start);
    return true;
  }

  const std::string& bytes_;
  std::size_t position_;
};

// Reads element instances from a binary body: fixed-size scalars, lists of a stored length.
class PlyBinaryBody {
 public:
  PlyBinaryBody(const std::string& bytes, std::size_t offset, bool big_endian)
      : bytes_(bytes), position_(offset), big_endian_(big_endian) {}

  bool read_instance(const PlyElement& element) {
    for (const PlyProperty& property : element.properties) {
      std::uint64_t n_items = 1;
      if (property.list_count_bytes > 0) {
        if (remaining() < property.list_count_bytes) return false;
        n_items = unsigned_at(position_, property.list_count_bytes);
        position_ += property.list_count_bytes;
      }
      if (remaining() / property.value_bytes < n_items) return false;
      position_ += n_items * property.value_bytes;
    }
    return true;
  }

 private:
  std::size_t remaining() const { return bytes_.size() - position_; }

  // A list length (read as unsigned: a negative length is as wrong as a huge one).
  std::uint64_t unsigned_at(std::size_t offset, std::size_t n_bytes) const {
    std::uint64_t value = 0;
    for (std::size_t b = 0; b < n_bytes; ++b) {
      const std::size_t byte_idx = big_endian_ ? b : n_bytes - 1 - b;
      value = (value << 8) | static_cast<unsigned char>(bytes_[offset + byte_idx]);
    }
    return value;
  }

  const std::string& bytes_;
  std::size_t position_;
  bool big_endian_;
};

// An ASCII body whose tokens run out shows the shortfall in the last element even when an earlier
// count is the wrong one; the lines (one element each, as every writer does it) tell which.
std::string ascii_line_summary(const std::string& bytes, const PlyLayout& layout) {
  std::uint64_t n_declared = 0;
  for (const PlyElement& element : layout.elements)
    n_declared += element.properties.empty() ? 0 : element.n_declared;
  std::size_t n_lines = 0;
  for (const std::string& line : split_lines(bytes.substr(layout.body_offset))) {
    n_lines += line.find_first_not_of(" \t") == std::string::npos ? 0 : 1;
  }
  return "; the body has " + std::to_string(n_lines) + " lines for the " + std::to_string(n_declared) +
         " elements the header declares, one per line";
}

void check_ply_element_counts(const std::filesystem::path& file) {
  const std::string bytes = file_head(file, std::filesystem::file_size(file));
  // A header cut short before its end_header line sends assimp into an endless loop (issue 16).
  require(bytes.rfind("ply", 0) != 0 || bytes.find("end_header") != std::string::npos, file, "header",
          "ends before its end_header line (a truncated file)");
  const std::optional<PlyLayout> layout = parse_ply_header(bytes);
  if (!layout) return;
  const bool ascii = layout->format == "ascii";
  if (!ascii && layout->format != "binary_little_endian" && layout->format != "binary_big_endian") return;
  PlyAsciiBody ascii_body(bytes, layout->body_offset);
  PlyBinaryBody binary_body(bytes, layout->body_offset, layout->format == "binary_big_endian");
  for (const PlyElement& element : layout->elements) {
    // An element without properties takes no bytes; its count cannot be wrong.
    if (element.properties.empty()) continue;
    for (std::uint64_t instance_idx = 0; instance_idx < element.n_declared; ++instance_idx) {
      const bool complete =
          ascii ? ascii_body.read_instance(file, element, instance_idx) : binary_body.read_instance(element);
      if (complete) continue;
      throw Error(file, "element " + element.name,
                  "the header declares " + std::to_string(element.n_declared) + " " + element.name +
                      " elements, the file holds " + std::to_string(instance_idx) +
                      (ascii ? ascii_line_summary(bytes, *layout) : std::string()) +
                      " (truncated file, or a wrong count in the header)");
    }
  }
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
