// `hepaflow import`: surfaces from 3D Slicer and other tools to one clean, closed LPS-mm surface.
#pragma once

#include <CLI/CLI.hpp>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "segmentation/surface.h"

namespace hepaflow {

// What one import run produced, for its summary line.
struct ImportResult {
  ImportReport report;
  std::size_t n_vertices = 0;
  std::size_t n_triangles = 0;
  double volume_mm3 = 0.0;  // signed; meaningful for closed surfaces
  double area_mm2 = 0.0;
  std::vector<double> parts_volume_mm3;  // with a union: each part's own volume
};

// The driver: imports `inputs` into one surface and writes it to `output` (.stl or .vtp, by the
// extension, atomically), then records the run in `<output folder>/manifest.json`. With
// `union_voxel_mm` the inputs are overlapping closed parts and the result is their union
// (segmentation/surface_union.h); without it they are stitched along shared vertices, and a merged
// closed surface that comes out inside-out is refused.
ImportResult run_import(const std::vector<std::filesystem::path>& inputs, const std::filesystem::path& output,
                        const ImportOptions& options, bool allow_open,
                        const std::optional<double>& union_voxel_mm = std::nullopt);

// One line: vertices, triangles, holes filled, volume (mm³) and area (mm²).
std::string import_summary(const std::filesystem::path& output, const ImportResult& result);

// `hepaflow import SURFACE [SURFACE...] --output S.stl [--ras] [--units mm|cm|m] [--no-repair]
// [--allow-open] [--union [--union-voxel-mm V]]`.
void setup_import_command(CLI::App& app);

}  // namespace hepaflow
