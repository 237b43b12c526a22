#include "pipeline/vtk_files.h"

#include <vtkErrorCode.h>
#include <vtkFieldData.h>
#include <vtkPolyDataReader.h>
#include <vtkStringArray.h>
#include <vtkXMLPolyDataReader.h>
#include <vtkXMLPolyDataWriter.h>

#include "pipeline/atomic_file.h"
#include "pipeline/declared_counts.h"
#include "pipeline/error.h"

namespace hepaflow {
namespace {

void set_field_string(vtkPolyData* polydata, const std::string& name, const std::string& value) {
  vtkFieldData* field_data = polydata->GetFieldData();
  field_data->RemoveArray(name.c_str());
  auto array = vtkSmartPointer<vtkStringArray>::New();
  array->SetName(name.c_str());
  array->InsertNextValue(value);
  field_data->AddArray(array);
}

}  // namespace

void write_vtp(const std::filesystem::path& file, vtkPolyData* polydata, const std::string& length_unit) {
  set_field_string(polydata, "SPACE", "LPS");
  set_field_string(polydata, "LengthUnit", length_unit);
  write_atomically(file, [&](const std::filesystem::path& temporary) {
    auto writer = vtkSmartPointer<vtkXMLPolyDataWriter>::New();
    writer->SetFileName(temporary.c_str());
    writer->SetInputData(polydata);
    writer->SetDataModeToAppended();
    writer->EncodeAppendedDataOff();
    writer->SetCompressorTypeToZLib();
    // Write() can report success after a short write (a full disk); the error code says otherwise.
    if (writer->Write() != 1 || writer->GetErrorCode() != vtkErrorCode::NoError) {
      throw Error(file, "",
                  std::string("VTK could not write the file: ") +
                      vtkErrorCode::GetStringFromErrorCode(writer->GetErrorCode()));
    }
  });
}

vtkSmartPointer<vtkPolyData> read_polydata(const std::filesystem::path& file) {
  if (!std::filesystem::exists(file)) throw Error(file, "", "no such file");
  const std::string extension = file.extension().string();
  vtkSmartPointer<vtkPolyData> polydata;
  if (extension == ".vtp") {
    auto reader = vtkSmartPointer<vtkXMLPolyDataReader>::New();
    if (reader->CanReadFile(file.c_str()) == 0) throw Error(file, "", "not a readable VTK XML polydata file");
    reader->SetFileName(file.c_str());
    reader->Update();
    polydata = reader->GetOutput();
  } else if (extension == ".vtk") {
    auto reader = vtkSmartPointer<vtkPolyDataReader>::New();
    reader->SetFileName(file.c_str());
    if (reader->IsFilePolyData() == 0) throw Error(file, "", "not a legacy VTK polydata file");
    // VTK's legacy reader fills missing points with zeros and crashes on missing cells.
    check_legacy_vtk_counts(file);
    reader->Update();
    polydata = reader->GetOutput();
  } else {
    throw Error(file, "", "unknown extension '" + extension + "' (expected .vtp or .vtk)");
  }
  if (polydata == nullptr || polydata->GetNumberOfPoints() == 0) {
    throw Error(file, "", "corrupt or empty polydata (no points)");
  }
  return polydata;
}

std::string field_data_string(vtkPolyData* polydata, const std::string& name) {
  auto* array = vtkStringArray::SafeDownCast(polydata->GetFieldData()->GetAbstractArray(name.c_str()));
  if (array == nullptr || array->GetNumberOfValues() == 0) return "";
  return array->GetValue(0);
}

}  // namespace hepaflow
