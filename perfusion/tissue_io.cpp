#include "perfusion/tissue_io.h"

#include <vtkCellArray.h>
#include <vtkDataArray.h>
#include <vtkDoubleArray.h>
#include <vtkFieldData.h>
#include <vtkFloatArray.h>
#include <vtkIdTypeArray.h>
#include <vtkIntArray.h>
#include <vtkPLYReader.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "pipeline/atomic_file.h"
#include "pipeline/csv.h"
#include "pipeline/declared_counts.h"
#include "pipeline/error.h"
#include "pipeline/vtk_files.h"

namespace hepaflow {
namespace {

std::string lower(std::string text) {
  for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return text;
}

std::vector<Point3> points_of(vtkPolyData* polydata) {
  std::vector<Point3> points(static_cast<std::size_t>(polydata->GetNumberOfPoints()));
  for (vtkIdType i = 0; i < polydata->GetNumberOfPoints(); ++i) {
    polydata->GetPoint(i, points[static_cast<std::size_t>(i)].data());
  }
  return points;
}

std::vector<Point3> read_ply_points(const std::filesystem::path& file) {
  auto reader = vtkSmartPointer<vtkPLYReader>::New();
  // CanReadFile checks the magic line and the header, so a text file renamed .ply becomes a clear
  // Error instead of VTK's log output.
  if (reader->CanReadFile(file.c_str()) == 0) {
    throw Error(file, "header", "not a readable PLY file (bad magic line or header)");
  }
  // VTK's reader makes up the vertices a cut-short file does not hold.
  check_ply_element_counts(file);
  reader->SetFileName(file.c_str());
  reader->Update();
  return points_of(reader->GetOutput());
}

std::vector<Point3> read_csv_points(const std::filesystem::path& file) {
  const CsvTable table = read_csv(file);
  static const std::array<std::array<const char*, 3>, 3> kNames = {
      {{"x", "y", "z"}, {"x_mm", "y_mm", "z_mm"}, {"Points:0", "Points:1", "Points:2"}}};
  for (const auto& names : kNames) {
    std::array<std::size_t, 3> column_idx{};
    bool found = true;
    for (int axis = 0; axis < 3 && found; ++axis) {
      // ParaView writes its headers in double quotes.
      const auto it = std::find_if(table.header.begin(), table.header.end(), [&](std::string name) {
        if (name.size() >= 2 && name.front() == '"' && name.back() == '"')
          name = name.substr(1, name.size() - 2);
        return name == names[axis];
      });
      found = it != table.header.end();
      if (found) column_idx[axis] = static_cast<std::size_t>(it - table.header.begin());
    }
    if (!found) continue;
    std::vector<Point3> points;
    points.reserve(table.rows.size());
    for (const auto& row : table.rows)
      points.push_back({row[column_idx[0]], row[column_idx[1]], row[column_idx[2]]});
    return points;
  }
  throw Error(file, "header",
              "no coordinate columns (expected x,y,z or x_mm,y_mm,z_mm or Points:0,Points:1,Points:2)");
}

// Little-endian bytes of a 32-bit value, whatever the host.
template <class T>
void put_le32(std::string& out, T value) {
  static_assert(sizeof(T) == 4);
  auto bits = std::bit_cast<std::uint32_t>(value);
  for (int byte = 0; byte < 4; ++byte) {
    out += static_cast<char>(bits & 0xFFu);
    bits >>= 8;
  }
}

void check_lengths(const std::filesystem::path& file, std::size_t n_points,
                   const std::vector<PointArray>& arrays) {
  for (const PointArray& array : arrays) {
    if (array.values.size() != n_points) {
      throw Error(file, "array " + array.name,
                  "has " + std::to_string(array.values.size()) + " values for " + std::to_string(n_points) +
                      " points");
    }
  }
}

}  // namespace

std::vector<Point3> read_tissue_points(const std::filesystem::path& file) {
  if (!std::filesystem::is_regular_file(file)) throw Error(file, "", "no such file");
  const std::string extension = lower(file.extension().string());
  std::vector<Point3> points;
  if (extension == ".ply") {
    points = read_ply_points(file);
  } else if (extension == ".csv") {
    points = read_csv_points(file);
  } else if (extension == ".vtp" || extension == ".vtk") {
    points = points_of(read_polydata(file));
  } else {
    throw Error(file, "", "unknown tissue format '" + extension + "' (expected .ply, .csv, .vtp or .vtk)");
  }
  if (points.empty()) throw Error(file, "", "the tissue has no points");
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (const double coordinate : points[i]) {
      require(std::isfinite(coordinate), file, "point " + std::to_string(i), "non-finite coordinate");
    }
  }
  return points;
}

double BoundingBox::diagonal_mm() const {
  return std::hypot(max_mm[0] - min_mm[0], max_mm[1] - min_mm[1], max_mm[2] - min_mm[2]);
}

double BoundingBox::distance_mm(const Point3& p) const {
  std::array<double, 3> outside{};
  for (int axis = 0; axis < 3; ++axis) {
    outside[axis] = std::max({0.0, min_mm[axis] - p[axis], p[axis] - max_mm[axis]});
  }
  return std::hypot(outside[0], outside[1], outside[2]);
}

BoundingBox bounding_box(const std::vector<Point3>& points) {
  BoundingBox box;
  box.min_mm.fill(std::numeric_limits<double>::infinity());
  box.max_mm.fill(-std::numeric_limits<double>::infinity());
  for (const Point3& p : points) {
    for (int axis = 0; axis < 3; ++axis) {
      box.min_mm[axis] = std::min(box.min_mm[axis], p[axis]);
      box.max_mm[axis] = std::max(box.max_mm[axis], p[axis]);
    }
  }
  return box;
}

std::optional<std::array<double, 3>> grid_spacing_mm(const std::vector<Point3>& points) {
  constexpr double kMergeTolerance_mm = 1e-3;
  constexpr double kMultipleTolerance = 0.01;
  std::array<double, 3> spacing{};
  std::vector<double> values(points.size());
  for (int axis = 0; axis < 3; ++axis) {
    for (std::size_t i = 0; i < points.size(); ++i) values[i] = points[i][axis];
    std::sort(values.begin(), values.end());
    std::vector<double> distinct;
    for (const double v : values) {
      if (distinct.empty() || v - distinct.back() > kMergeTolerance_mm) distinct.push_back(v);
    }
    if (distinct.size() < 2) return std::nullopt;
    double smallest_gap = std::numeric_limits<double>::infinity();
    for (std::size_t i = 1; i < distinct.size(); ++i)
      smallest_gap = std::min(smallest_gap, distinct[i] - distinct[i - 1]);
    // Every gap is k voxels; the spacing is refined over all of them so that it is not the rounding of
    // a single gap.
    double sum_gaps = 0.0;
    double sum_multiples = 0.0;
    for (std::size_t i = 1; i < distinct.size(); ++i) {
      const double gap = distinct[i] - distinct[i - 1];
      const double multiple = std::round(gap / smallest_gap);
      if (std::abs(gap - multiple * smallest_gap) > kMultipleTolerance * smallest_gap) return std::nullopt;
      sum_gaps += gap;
      sum_multiples += multiple;
    }
    spacing[axis] = sum_gaps / sum_multiples;
  }
  return spacing;
}

void write_tissue_vtp(const std::filesystem::path& file, const std::vector<Point3>& points,
                      const std::vector<PointArray>& arrays, const std::vector<FieldValue>& field_values) {
  check_lengths(file, points.size(), arrays);
  const auto n_points = static_cast<vtkIdType>(points.size());
  auto vtk_points = vtkSmartPointer<vtkPoints>::New();
  vtk_points->SetDataTypeToFloat();
  vtk_points->SetNumberOfPoints(n_points);
  for (vtkIdType i = 0; i < n_points; ++i)
    vtk_points->SetPoint(i, points[static_cast<std::size_t>(i)].data());

  auto offsets = vtkSmartPointer<vtkIdTypeArray>::New();
  auto connectivity = vtkSmartPointer<vtkIdTypeArray>::New();
  offsets->SetNumberOfValues(n_points + 1);
  connectivity->SetNumberOfValues(n_points);
  for (vtkIdType i = 0; i <= n_points; ++i) offsets->SetValue(i, i);
  for (vtkIdType i = 0; i < n_points; ++i) connectivity->SetValue(i, i);
  auto vertices = vtkSmartPointer<vtkCellArray>::New();
  vertices->SetData(offsets, connectivity);

  auto polydata = vtkSmartPointer<vtkPolyData>::New();
  polydata->SetPoints(vtk_points);
  polydata->SetVerts(vertices);
  for (const PointArray& array : arrays) {
    vtkSmartPointer<vtkDataArray> data;
    if (array.integer) {
      auto ints = vtkSmartPointer<vtkIntArray>::New();
      ints->SetNumberOfValues(n_points);
      for (vtkIdType i = 0; i < n_points; ++i)
        ints->SetValue(i, static_cast<int>(array.values[static_cast<std::size_t>(i)]));
      data = ints;
    } else {
      auto floats = vtkSmartPointer<vtkFloatArray>::New();
      floats->SetNumberOfValues(n_points);
      for (vtkIdType i = 0; i < n_points; ++i)
        floats->SetValue(i, static_cast<float>(array.values[static_cast<std::size_t>(i)]));
      data = floats;
    }
    data->SetName(array.name.c_str());
    polydata->GetPointData()->AddArray(data);
  }
  for (const auto& [name, value] : field_values) {
    auto field = vtkSmartPointer<vtkDoubleArray>::New();
    field->SetName(name.c_str());
    field->InsertNextValue(value);
    polydata->GetFieldData()->AddArray(field);
  }
  write_vtp(file, polydata, "mm");
}

void write_tissue_ply(const std::filesystem::path& file, const std::vector<Point3>& points,
                      const std::vector<PointArray>& arrays, const std::vector<std::string>& comments) {
  check_lengths(file, points.size(), arrays);
  std::string header = "ply\nformat binary_little_endian 1.0\n";
  for (const std::string& comment : comments) header += "comment " + comment + "\n";
  header += "element vertex " + std::to_string(points.size()) + "\n";
  header += "property float x\nproperty float y\nproperty float z\n";
  for (const PointArray& array : arrays)
    header += std::string("property ") + (array.integer ? "int " : "float ") + array.name + "\n";
  header += "end_header\n";

  std::string body;
  body.reserve(points.size() * 4 * (3 + arrays.size()));
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (const double coordinate : points[i]) put_le32(body, static_cast<float>(coordinate));
    for (const PointArray& array : arrays) {
      if (array.integer) {
        put_le32(body, static_cast<std::int32_t>(array.values[i]));
      } else {
        put_le32(body, static_cast<float>(array.values[i]));
      }
    }
  }
  write_stream_atomically(
      file,
      [&](std::ostream& out) {
        out.write(header.data(), static_cast<std::streamsize>(header.size()));
        out.write(body.data(), static_cast<std::streamsize>(body.size()));
      },
      true);
}

TissueValues read_tissue_vtp(const std::filesystem::path& file, const std::vector<std::string>& array_names) {
  const vtkSmartPointer<vtkPolyData> polydata = read_polydata(file);
  TissueValues values;
  values.points = points_of(polydata);
  for (const std::string& name : array_names) {
    vtkDataArray* data = polydata->GetPointData()->GetArray(name.c_str());
    if (data == nullptr) throw Error(file, "array " + name, "no such point array");
    if (data->GetNumberOfComponents() != 1 || data->GetNumberOfTuples() != polydata->GetNumberOfPoints()) {
      throw Error(file, "array " + name, "is not one value per point");
    }
    PointArray array;
    array.name = name;
    array.integer = data->GetDataType() != VTK_FLOAT && data->GetDataType() != VTK_DOUBLE;
    array.values.resize(static_cast<std::size_t>(data->GetNumberOfTuples()));
    for (vtkIdType i = 0; i < data->GetNumberOfTuples(); ++i) {
      array.values[static_cast<std::size_t>(i)] = data->GetTuple1(i);
    }
    values.arrays.push_back(std::move(array));
  }
  return values;
}

}  // namespace hepaflow
