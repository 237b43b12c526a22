// results.vtp: kept in its own file because it is the solver's only VTK user.
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDoubleArray.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyLine.h>

#include <algorithm>
#include <cmath>

#include "pipeline/vtk_files.h"
#include "solver/results.h"

namespace hepaflow::solver {

std::filesystem::path write_result_vtp(const std::filesystem::path& folder, const Network& network,
                                       const SimulationResult& result) {
  vtkNew<vtkPoints> points;
  vtkNew<vtkCellArray> lines;
  vtkNew<vtkDoubleArray> pressure, flow, wss;
  pressure->SetName("p_mean_mmHg");
  flow->SetName("q_mean_ml_s");
  wss->SetName("wss_mean_Pa");
  vtkNew<vtkIntArray> vessel_id;
  vessel_id->SetName("vessel_id");
  for (const Vessel& vessel : network.vessels) {
    const VesselResult& r = result.vessels[static_cast<std::size_t>(vessel.id)];
    if (vessel.points.size() < 2) continue;
    // Arc length along the centerline, normalised to [0, 1], to place the grid points on it.
    std::vector<double> s(vessel.points.size(), 0.0);
    for (std::size_t i = 1; i < s.size(); ++i) {
      double d2 = 0.0;
      for (int k = 0; k < 3; ++k) {
        const double d = vessel.points[i].position[static_cast<std::size_t>(k)] -
                         vessel.points[i - 1].position[static_cast<std::size_t>(k)];
        d2 += d * d;
      }
      s[i] = s[i - 1] + std::sqrt(d2);
    }
    if (s.back() <= 0.0) continue;
    vtkNew<vtkPolyLine> line;
    std::size_t seg = 0;
    for (int j = 0; j < r.n_points; ++j) {
      const double target = s.back() * j / (r.n_points - 1);
      while (seg + 2 < s.size() && s[seg + 1] < target) ++seg;
      const double w =
          s[seg + 1] > s[seg] ? std::clamp((target - s[seg]) / (s[seg + 1] - s[seg]), 0.0, 1.0) : 0.0;
      double x[3];
      for (int k = 0; k < 3; ++k) {
        const auto uk = static_cast<std::size_t>(k);
        x[k] = (1.0 - w) * vessel.points[seg].position[uk] + w * vessel.points[seg + 1].position[uk];
      }
      line->GetPointIds()->InsertNextId(points->InsertNextPoint(x));
      const auto uj = static_cast<std::size_t>(j);
      pressure->InsertNextValue(r.mean_p[uj] / kDynPerCm2PerMmHg);
      flow->InsertNextValue(r.mean_q[uj]);
      wss->InsertNextValue(r.mean_wss[uj] * kPaPerDynPerCm2);
    }
    lines->InsertNextCell(line);
    vessel_id->InsertNextValue(vessel.id);
  }
  vtkNew<vtkPolyData> polydata;
  polydata->SetPoints(points);
  polydata->SetLines(lines);
  polydata->GetPointData()->AddArray(pressure);
  polydata->GetPointData()->AddArray(flow);
  polydata->GetPointData()->AddArray(wss);
  polydata->GetCellData()->AddArray(vessel_id);
  std::filesystem::path file = folder / "results.vtp";
  write_vtp(file, polydata, length_unit_name(network.length_unit));
  return file;
}

}  // namespace hepaflow::solver
