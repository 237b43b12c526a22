#include "segmentation/segment.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <set>
#include <sstream>

#include "pipeline/error.h"
#include "pipeline/options.h"
#include "pipeline/progress.h"
#include "segmentation/qc_images.h"
#include "segmentation/tissue.h"
#include "segmentation/volume_io.h"

namespace hepaflow {
namespace {

double parse_number(const std::string& token, const std::string& text, const std::string& what) {
  const char* begin = token.c_str();
  char* end = nullptr;
  const double value = std::strtod(begin, &end);
  if (token.empty() || end != begin + token.size() || std::isnan(value)) {
    throw Error("", "'" + text + "'", what + " '" + token + "' is not a number");
  }
  return value;
}

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream stream(text);
  while (std::getline(stream, part, separator)) parts.push_back(part);
  if (!text.empty() && text.back() == separator) parts.emplace_back();
  return parts;
}

std::array<double, 3> parse_triple(const std::string& token, const std::string& text,
                                   const std::string& what) {
  const std::vector<std::string> parts = split(token, ',');
  if (parts.size() != 3)
    throw Error("", "'" + text + "'", what + " '" + token + "' must be three numbers X,Y,Z");
  return {parse_number(parts[0], text, what), parse_number(parts[1], text, what),
          parse_number(parts[2], text, what)};
}

// NAME=REST, with NAME non-empty.
std::pair<std::string, std::string> split_name(const std::string& text, const std::string& form) {
  const std::size_t equals = text.find('=');
  if (equals == std::string::npos || equals == 0) {
    throw Error("", "'" + text + "'", "expected " + form);
  }
  return {text.substr(0, equals), text.substr(equals + 1)};
}

StructureSpec& structure_named(std::vector<StructureSpec>& structures, const std::string& name,
                               const std::string& text) {
  for (StructureSpec& s : structures) {
    if (s.name == name) return s;
  }
  throw Error("", "'" + text + "'",
              "names structure '" + name + "', which no --structure or --labels defines");
}

template <class T>
T toml_get(const toml::table& table, const std::string& key, const std::filesystem::path& file,
           const std::string& item) {
  return options_detail::toml_to<T>(table.at(key), file, item + "." + key, {});
}

std::array<double, 3> toml_triple(const toml::table& table, const std::string& key,
                                  const std::filesystem::path& file, const std::string& item) {
  const auto values = toml_get<std::vector<double>>(table, key, file, item);
  require(values.size() == 3, file, item + "." + key, "must be three numbers [x, y, z] (LPS mm)");
  return {values[0], values[1], values[2]};
}

StructureSpec read_structure_table(const toml::value& node, const std::filesystem::path& file,
                                   const std::string& item) {
  require(node.is_table(), file, item, "must be a table with name, window or label, seeds...");
  const toml::table& table = node.as_table();
  static const std::set<std::string> kKeys = {"name",       "window",     "label",      "seeds",
                                              "roi_min_mm", "roi_max_mm", "cut_planes", "half_maximum"};
  for (const auto& [key, value] : table) {
    std::string key_item = item;
    key_item += '.';
    key_item += key;
    require(kKeys.count(key) > 0, file, key_item,
            "unknown key (known keys: cut_planes, half_maximum, label, name, roi_max_mm, roi_min_mm, seeds, "
            "window)");
  }
  StructureSpec structure;
  require(table.count("name") > 0, file, item, "needs a name");
  structure.name = toml_get<std::string>(table, "name", file, item);
  const std::string named = item + " (" + structure.name + ")";
  require((table.count("window") > 0) != (table.count("label") > 0), file, named,
          "needs exactly one of window = [lo, hi] (HU) and label = value");
  if (table.count("window") > 0) {
    const auto window = toml_get<std::vector<double>>(table, "window", file, named);
    require(window.size() == 2, file, named + ".window", "must be [lo, hi]");
    structure.lower = window[0];
    structure.upper = window[1];
  } else {
    structure.from_label_map = true;
    structure.lower = structure.upper =
        static_cast<double>(toml_get<std::int64_t>(table, "label", file, named));
  }
  if (table.count("seeds") > 0) {
    const auto seeds = toml_get<std::vector<std::vector<double>>>(table, "seeds", file, named);
    for (std::size_t s = 0; s < seeds.size(); ++s) {
      require(seeds[s].size() == 3, file, named + ".seeds[" + std::to_string(s) + "]",
              "must be [x, y, z] (LPS mm)");
      structure.seeds_mm.push_back({seeds[s][0], seeds[s][1], seeds[s][2]});
    }
  }
  require((table.count("roi_min_mm") > 0) == (table.count("roi_max_mm") > 0), file, named,
          "roi_min_mm and roi_max_mm go together");
  if (table.count("roi_min_mm") > 0) {
    structure.roi =
        RoiBox{toml_triple(table, "roi_min_mm", file, named), toml_triple(table, "roi_max_mm", file, named)};
  }
  if (table.count("half_maximum") > 0)
    structure.half_maximum = toml_get<bool>(table, "half_maximum", file, named);
  if (table.count("cut_planes") > 0) {
    const toml::value& planes = table.at("cut_planes");
    require(planes.is_array(), file, named + ".cut_planes", "must be an array of {point_mm, normal} tables");
    std::size_t p = 0;
    for (const toml::value& plane : planes.as_array()) {
      const std::string plane_item = named + ".cut_planes[" + std::to_string(p++) + "]";
      require(plane.is_table() && plane.as_table().size() == 2 && plane.as_table().count("point_mm") > 0 &&
                  plane.as_table().count("normal") > 0,
              file, plane_item, "must be a table { point_mm = [x, y, z], normal = [x, y, z] }");
      structure.cut_planes.push_back(CutPlane{toml_triple(plane.as_table(), "point_mm", file, plane_item),
                                              toml_triple(plane.as_table(), "normal", file, plane_item)});
    }
  }
  return structure;
}

nlohmann::json triple_json(const std::array<double, 3>& v) {
  return nlohmann::json::array({v[0], v[1], v[2]});
}

}  // namespace

StructureSpec parse_structure_argument(const std::string& text, bool label) {
  const std::string form = label ? "NAME=VALUE[@X,Y,Z]..." : "NAME=LO:HI[@X,Y,Z]...";
  auto [name, rest] = split_name(text, form);
  StructureSpec structure;
  structure.name = name;
  std::vector<std::string> parts = split(rest, '@');
  if (parts.empty() || parts[0].empty()) throw Error("", "'" + text + "'", "expected " + form);
  if (label) {
    structure.from_label_map = true;
    structure.lower = structure.upper = parse_number(parts[0], text, "label value");
    require(structure.lower == std::round(structure.lower), "", "'" + text + "'",
            "a label value must be an integer");
  } else {
    const std::vector<std::string> window = split(parts[0], ':');
    if (window.size() != 2) throw Error("", "'" + text + "'", "the window must be LO:HI (e.g. 28.05:255)");
    structure.lower = parse_number(window[0], text, "window bound");
    structure.upper = parse_number(window[1], text, "window bound");
  }
  for (std::size_t p = 1; p < parts.size(); ++p)
    structure.seeds_mm.push_back(parse_triple(parts[p], text, "seed"));
  return structure;
}

void parse_roi_argument(const std::string& text, std::vector<StructureSpec>& structures) {
  const std::string form = "NAME=XMIN,YMIN,ZMIN:XMAX,YMAX,ZMAX";
  auto [name, rest] = split_name(text, form);
  const std::vector<std::string> corners = split(rest, ':');
  if (corners.size() != 2) throw Error("", "'" + text + "'", "expected " + form);
  structure_named(structures, name, text).roi =
      RoiBox{parse_triple(corners[0], text, "ROI corner"), parse_triple(corners[1], text, "ROI corner")};
}

void parse_cut_argument(const std::string& text, std::vector<StructureSpec>& structures) {
  const std::string form = "NAME=PX,PY,PZ:NX,NY,NZ";
  auto [name, rest] = split_name(text, form);
  const std::vector<std::string> parts = split(rest, ':');
  if (parts.size() != 2) throw Error("", "'" + text + "'", "expected " + form);
  structure_named(structures, name, text)
      .cut_planes.push_back(
          CutPlane{parse_triple(parts[0], text, "cut point"), parse_triple(parts[1], text, "cut normal")});
}

void parse_half_maximum_argument(const std::string& text, std::vector<StructureSpec>& structures) {
  structure_named(structures, text, text).half_maximum = true;
}

void SegmentOptions::check() const {
  require(!input.empty(), "segment needs an input volume (--input)");
  require(!output.empty(), "segment needs an output folder (--output)");
  require(!structures.empty(), "segment needs at least one structure (--structure or --labels)");
  require(tissue_step >= 1, "tissue_step must be at least 1");
  require(qc_window_lo < qc_window_hi, "qc_window_lo must be below qc_window_hi");
  cleanup.check();
  surface.check();
  std::set<std::string> names;
  for (const StructureSpec& s : structures) {
    require(names.insert(s.name).second, "", "structure " + s.name, "is defined twice");
    require(
        s.from_label_map == structures.front().from_label_map, "", "structure " + s.name,
        "mixes label-map and intensity-window structures; one input is either a CT volume or a label map");
  }
  require(tissue.empty() || names.count(tissue) > 0, "", "tissue",
          "names structure '" + tissue + "', which is not among the structures");
}

void read_segment_options(const toml::table& section, SegmentOptions& options,
                          const std::filesystem::path& file, const std::string& section_name,
                          const std::filesystem::path& base_dir) {
  toml::table flat = section;
  const std::string item = section_name.empty() ? "structures" : section_name + ".structures";
  if (const auto found = flat.find("structures"); found != flat.end()) {
    require(found->second.is_array(), file, item, "must be an array of tables ([[" + item + "]])");
    options.structures.clear();
    std::size_t s = 0;
    for (const toml::value& node : found->second.as_array()) {
      options.structures.push_back(read_structure_table(node, file, item + "[" + std::to_string(s++) + "]"));
    }
    flat.erase(found);
  }
  read_options(flat, options, file, section_name, base_dir);
}

nlohmann::json segment_options_json(const SegmentOptions& options) {
  nlohmann::json json = options_to_json(options);
  json["structures"] = nlohmann::json::array();
  for (const StructureSpec& s : options.structures) {
    nlohmann::json entry = {{"name", s.name}};
    if (s.from_label_map) {
      entry["label"] = s.lower;
    } else {
      entry["window_hu"] = nlohmann::json::array({s.lower, s.upper});
    }
    entry["seeds_mm"] = nlohmann::json::array();
    for (const auto& seed : s.seeds_mm) entry["seeds_mm"].push_back(triple_json(seed));
    if (s.roi) entry["roi_mm"] = {triple_json(s.roi->min_mm), triple_json(s.roi->max_mm)};
    if (!s.from_label_map) entry["half_maximum"] = s.half_maximum;
    entry["cut_planes"] = nlohmann::json::array();
    for (const CutPlane& p : s.cut_planes) {
      entry["cut_planes"].push_back(
          {{"point_mm", triple_json(p.point_mm)}, {"normal", triple_json(p.normal)}});
    }
    json["structures"].push_back(entry);
  }
  return json;
}

std::vector<std::filesystem::path> segment_outputs(const SegmentOptions& options) {
  std::vector<std::filesystem::path> outputs;
  for (const StructureSpec& s : options.structures) {
    for (const char* suffix : {".mask.nii.gz", ".stl", ".vtp"})
      outputs.push_back(options.output / (s.name + suffix));
  }
  if (!options.tissue.empty()) outputs.push_back(options.output / "tissue.ply");
  if (options.qc) {
    std::vector<std::string> prefixes = {""};
    for (const StructureSpec& s : options.structures) {
      if (!s.seeds_mm.empty()) prefixes.push_back(s.name + "_");
    }
    for (const std::string& prefix : prefixes) {
      for (const char* view : {"axial", "coronal", "sagittal"}) {
        outputs.push_back(options.output / "qc" / (prefix + view + ".png"));
      }
    }
  }
  return outputs;
}

SegmentReport run_segment(const SegmentOptions& options) {
  options.check();
  const bool labels = options.structures.front().from_label_map;
  // The label map stays integer for selection; the QC pictures show it as grey values.
  Volume volume;
  LabelMap label_map;
  if (labels) {
    label_map = read_label_map(options.input);
  } else {
    volume = read_volume(options.input);
  }
  const ImageGeometry geometry = labels ? label_map.geometry : volume.geometry;
  for (const StructureSpec& s : options.structures) check_structure(s, geometry, options.input);

  SegmentReport report;
  std::map<std::string, Mask> masks;
  Progress progress("segment", options.structures.size());
  for (const StructureSpec& s : options.structures) {
    Mask mask = labels ? segment_structure(label_map, s, options.cleanup, options.input)
                       : segment_structure(volume, s, options.cleanup, options.input);
    const std::filesystem::path mask_file = options.output / (s.name + ".mask.nii.gz");
    write_mask(mask_file, mask);
    const TriangleMesh surface = extract_surface(mask, options.surface, "structure " + s.name);
    write_surface_stl(options.output / (s.name + ".stl"), surface);
    write_surface_vtp(options.output / (s.name + ".vtp"), surface);

    StructureReport entry;
    entry.name = s.name;
    entry.n_voxels = count_voxels(mask);
    entry.mask_volume_mm3 = static_cast<double>(entry.n_voxels) * geometry.voxel_volume_mm3();
    entry.surface_volume_mm3 = enclosed_volume_mm3(surface);
    entry.n_triangles = surface.triangles.size();
    entry.euler_characteristic = mesh_topology(surface).euler_characteristic;
    report.structures.push_back(entry);
    for (const char* suffix : {".mask.nii.gz", ".stl", ".vtp"})
      report.outputs.push_back(options.output / (s.name + suffix));
    masks.emplace(s.name, std::move(mask));
    progress.advance();
  }
  progress.finish();

  if (!options.tissue.empty()) {
    const std::filesystem::path file = options.output / "tissue.ply";
    write_tissue_points_ply(file, tissue_points(masks.at(options.tissue), options.tissue_step));
    report.outputs.push_back(file);
  }
  if (options.qc) {
    double label_max = 1.0;
    if (labels) {
      for (const std::int32_t value : label_map.voxels)
        label_max = std::max(label_max, static_cast<double>(value));
      volume.geometry = label_map.geometry;
      volume.voxels.assign(label_map.voxels.begin(), label_map.voxels.end());
      label_map = LabelMap{};
    }
    std::vector<QcOverlay> overlays;
    for (const StructureSpec& s : options.structures) overlays.push_back({s.name, &masks.at(s.name)});
    // Label maps hold small integers: stretch their range instead of the CT window.
    const double lo = labels ? 0.0 : options.qc_window_lo;
    const double hi = labels ? label_max : options.qc_window_hi;
    const std::filesystem::path folder = options.output / "qc";
    for (const auto& file :
         write_qc_images(folder, "", volume, overlays, volume_centre_mm(geometry), lo, hi)) {
      report.outputs.push_back(file);
    }
    for (const StructureSpec& s : options.structures) {
      if (s.seeds_mm.empty()) continue;
      for (const auto& file :
           write_qc_images(folder, s.name + "_", volume, overlays, s.seeds_mm.front(), lo, hi)) {
        report.outputs.push_back(file);
      }
    }
  }
  return report;
}

}  // namespace hepaflow
