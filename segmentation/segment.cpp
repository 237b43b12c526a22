#include "segmentation/segment.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <set>
#include <sstream>

#include "pipeline/atomic_file.h"
#include "pipeline/error.h"
#include "pipeline/format.h"
#include "pipeline/manifest.h"
#include "pipeline/options.h"
#include "pipeline/progress.h"
#include "segmentation/qc_images.h"
#include "segmentation/slicer_segmentation.h"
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
              "names structure '" + name + "', which no --structure, --labels or --segment defines");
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

// Every key of a [[structures]] table; the error for another names them all.
void check_structure_keys(const toml::table& table, const std::filesystem::path& file,
                          const std::string& item) {
  static const std::set<std::string> kKeys = {"name",  "window",     "label",       "segment",
                                              "seeds", "roi_min_mm", "roi_max_mm",  "cut_planes",
                                              "input", "clip",       "half_maximum"};
  std::string known;
  for (const std::string& key : kKeys) known += (known.empty() ? "" : ", ") + key;
  for (const auto& [key, value] : table) {
    std::string key_item = item;
    key_item += '.';
    key_item += key;
    require(kKeys.count(key) > 0, file, key_item, "unknown key (known keys: " + known + ")");
  }
}

// `window = [lo, hi]` (HU), `label = value` or `segment = "name"` (a 3D Slicer segment): exactly one.
void read_window_or_label(const toml::table& table, const std::filesystem::path& file,
                          const std::string& named, StructureSpec& structure) {
  require(table.count("window") + table.count("label") + table.count("segment") == 1, file, named,
          "needs exactly one of window = [lo, hi] (HU), label = value and segment = \"name\" (3D Slicer)");
  if (table.count("segment") > 0) {
    structure.from_label_map = true;
    structure.segment = toml_get<std::string>(table, "segment", file, named);
    require(!structure.segment.empty(), file, named + ".segment", "must name a segment");
  } else if (table.count("window") > 0) {
    const auto window = toml_get<std::vector<double>>(table, "window", file, named);
    require(window.size() == 2, file, named + ".window", "must be [lo, hi]");
    structure.lower = window[0];
    structure.upper = window[1];
  } else {
    structure.from_label_map = true;
    structure.lower = structure.upper =
        static_cast<double>(toml_get<std::int64_t>(table, "label", file, named));
  }
}

std::vector<std::array<double, 3>> read_seeds(const toml::table& table, const std::filesystem::path& file,
                                              const std::string& named) {
  std::vector<std::array<double, 3>> seeds_mm;
  const auto seeds = toml_get<std::vector<std::vector<double>>>(table, "seeds", file, named);
  for (std::size_t s = 0; s < seeds.size(); ++s) {
    require(seeds[s].size() == 3, file, named + ".seeds[" + std::to_string(s) + "]",
            "must be [x, y, z] (LPS mm)");
    seeds_mm.push_back({seeds[s][0], seeds[s][1], seeds[s][2]});
  }
  return seeds_mm;
}

// `clip = { tissue = "liver", margin_mm = 10 }`.
ClipSpec read_clip(const toml::value& clip, const std::filesystem::path& file, const std::string& named) {
  const std::string clip_item = named + ".clip";
  require(clip.is_table() && clip.as_table().count("tissue") > 0, file, clip_item,
          "must be a table { tissue = \"liver\", margin_mm = 10 }");
  for (const auto& [key, value] : clip.as_table()) {
    require(key == "tissue" || key == "margin_mm", file, std::string(clip_item).append(".").append(key),
            "unknown key (known keys: margin_mm, tissue)");
  }
  ClipSpec spec;
  spec.tissue = toml_get<std::string>(clip.as_table(), "tissue", file, clip_item);
  if (clip.as_table().count("margin_mm") > 0)
    spec.margin_mm = toml_get<double>(clip.as_table(), "margin_mm", file, clip_item);
  return spec;
}

// `cut_planes = [{ point_mm = [x, y, z], normal = [x, y, z] }, ...]`.
std::vector<CutPlane> read_cut_planes(const toml::value& planes, const std::filesystem::path& file,
                                      const std::string& named) {
  require(planes.is_array(), file, named + ".cut_planes", "must be an array of {point_mm, normal} tables");
  std::vector<CutPlane> cut_planes;
  std::size_t p = 0;
  for (const toml::value& plane : planes.as_array()) {
    const std::string plane_item = named + ".cut_planes[" + std::to_string(p++) + "]";
    require(plane.is_table() && plane.as_table().size() == 2 && plane.as_table().count("point_mm") > 0 &&
                plane.as_table().count("normal") > 0,
            file, plane_item, "must be a table { point_mm = [x, y, z], normal = [x, y, z] }");
    cut_planes.push_back(CutPlane{toml_triple(plane.as_table(), "point_mm", file, plane_item),
                                  toml_triple(plane.as_table(), "normal", file, plane_item)});
  }
  return cut_planes;
}

StructureSpec read_structure_table(const toml::value& node, const std::filesystem::path& file,
                                   const std::string& item) {
  require(node.is_table(), file, item, "must be a table with name, window or label, seeds...");
  const toml::table& table = node.as_table();
  check_structure_keys(table, file, item);
  StructureSpec structure;
  require(table.count("name") > 0, file, item, "needs a name");
  structure.name = toml_get<std::string>(table, "name", file, item);
  const std::string named = item + " (" + structure.name + ")";
  read_window_or_label(table, file, named, structure);
  if (table.count("seeds") > 0) structure.seeds_mm = read_seeds(table, file, named);
  require((table.count("roi_min_mm") > 0) == (table.count("roi_max_mm") > 0), file, named,
          "roi_min_mm and roi_max_mm go together");
  if (table.count("roi_min_mm") > 0) {
    structure.roi =
        RoiBox{toml_triple(table, "roi_min_mm", file, named), toml_triple(table, "roi_max_mm", file, named)};
  }
  if (table.count("half_maximum") > 0)
    structure.half_maximum = toml_get<bool>(table, "half_maximum", file, named);
  if (table.count("input") > 0) {
    const auto k = toml_get<std::int64_t>(table, "input", file, named);
    require(k >= 1, file, named + ".input", "must be the position (1, 2, ...) of one of the stage's inputs");
    structure.input_idx = static_cast<std::size_t>(k - 1);
  }
  if (table.count("clip") > 0) structure.clip = read_clip(table.at("clip"), file, named);
  if (table.count("cut_planes") > 0)
    structure.cut_planes = read_cut_planes(table.at("cut_planes"), file, named);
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

StructureSpec parse_segment_argument(const std::string& text) {
  const std::string form = "NAME=SEGMENT[@X,Y,Z]...";
  auto [name, rest] = split_name(text, form);
  StructureSpec structure;
  structure.name = name;
  std::vector<std::string> parts = split(rest, '@');
  if (parts.empty() || parts[0].empty()) throw Error("", "'" + text + "'", "expected " + form);
  structure.from_label_map = true;
  structure.segment = parts[0];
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

void parse_from_argument(const std::string& text, std::vector<StructureSpec>& structures) {
  auto [name, rest] = split_name(text, "NAME=K (K-th --input, from 1)");
  const double k = parse_number(rest, text, "input position");
  require(k >= 1.0 && k == std::round(k), "", "'" + text + "'", "the input position must be 1, 2, ...");
  structure_named(structures, name, text).input_idx = static_cast<std::size_t>(k) - 1;
}

void parse_clip_argument(const std::string& text, std::vector<StructureSpec>& structures) {
  auto [name, rest] = split_name(text, "NAME=TISSUE[:MARGIN_MM]");
  ClipSpec clip;
  const std::vector<std::string> parts = split(rest, ':');
  if (parts.empty() || parts[0].empty() || parts.size() > 2)
    throw Error("", "'" + text + "'", "expected NAME=TISSUE[:MARGIN_MM]");
  clip.tissue = parts[0];
  if (parts.size() == 2) clip.margin_mm = parse_number(parts[1], text, "margin");
  structure_named(structures, name, text).clip = clip;
}

void SegmentOptions::check() const {
  require_option(!input.empty(), "input", "is required");
  require_option(!output.empty(), "output", "is required");
  require(!structures.empty(), "segment needs at least one structure (--structure, --labels or --segment)");
  require_option(tissue_step >= 1, "tissue_step", "must be at least 1");
  require_option(qc_window_lo < qc_window_hi, "qc_window_lo", "must be below {qc_window_hi}");
  cleanup.check();
  surface.check();
  std::set<std::string> names;
  for (const StructureSpec& s : structures) {
    require(names.insert(s.name).second, "", "structure " + s.name, "is defined twice");
    require(s.input_idx < input.size(), "", "structure " + s.name,
            "comes from input " + std::to_string(s.input_idx + 1) + ", but only " +
                std::to_string(input.size()) + " --input " + (input.size() == 1 ? "is" : "are") + " given");
    for (const StructureSpec& other : structures) {
      require(other.input_idx != s.input_idx || other.from_label_map == s.from_label_map, "",
              "structure " + s.name,
              "mixes label-map and intensity-window structures on one input; an input is either a CT "
              "volume or a label map");
    }
  }
  for (const StructureSpec& s : structures) {
    if (!s.clip) continue;
    const std::string item = "structure " + s.name;
    require(names.count(s.clip->tissue) > 0 && s.clip->tissue != s.name, "", item,
            "is clipped to '" + s.clip->tissue + "', which is not another of the structures");
    require(std::isfinite(s.clip->margin_mm) && s.clip->margin_mm >= 0.0, "", item,
            "the clip margin must be a non-negative number of mm");
    for (const StructureSpec& t : structures) {
      require(t.name != s.clip->tissue || !t.clip, "", item,
              "is clipped to '" + t.name + "', which is itself clipped: clip to an unclipped structure");
    }
  }
  require_option(tissue.empty() || names.count(tissue) > 0, "tissue",
                 "names structure '" + tissue + "', which is not among the structures");
}

void read_segment_options(const toml::table& section, SegmentOptions& options,
                          const std::filesystem::path& file, const std::string& section_name,
                          const std::filesystem::path& base_dir) {
  toml::table flat = section;
  // One input may be written as a plain path.
  if (const auto found = flat.find("input"); found != flat.end() && found->second.is_string()) {
    found->second = toml::array{found->second};
  }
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
    if (!s.segment.empty()) {
      entry["segment"] = s.segment;
    } else if (s.from_label_map) {
      entry["label"] = s.lower;
    } else {
      entry["window_hu"] = nlohmann::json::array({s.lower, s.upper});
    }
    entry["seeds_mm"] = nlohmann::json::array();
    for (const auto& seed : s.seeds_mm) entry["seeds_mm"].push_back(triple_json(seed));
    if (s.roi) entry["roi_mm"] = {triple_json(s.roi->min_mm), triple_json(s.roi->max_mm)};
    if (!s.from_label_map) entry["half_maximum"] = s.half_maximum;
    entry["input"] = s.input_idx + 1;
    if (s.clip) entry["clip"] = {{"tissue", s.clip->tissue}, {"margin_mm", s.clip->margin_mm}};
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

namespace {

// The stage's inputs, each read as a label map or as a volume as its structures ask, all on the
// first input's grid.
struct Inputs {
  std::vector<LabelMap> label_maps;  // per input; empty for a volume; a Slicer segmentation's layer 0
  std::vector<std::vector<LabelMap>> further_layers;  // per input: a Slicer segmentation's layers 1...
  std::vector<Volume> volumes;                        // per input; empty for a label map
  std::vector<bool> is_label_map;
  ImageGeometry geometry;                       // the first input's
  std::map<std::string, std::size_t> layer_of;  // structures chosen by segment name: their layer

  const LabelMap& label_map(const StructureSpec& s) const {
    const auto layer = layer_of.find(s.name);
    if (layer == layer_of.end() || layer->second == 0) return label_maps[s.input_idx];
    return further_layers[s.input_idx][layer->second - 1];
  }
};

// Reads input `k`, a 3D Slicer segmentation, into `inputs`, and gives each of its structures chosen
// by segment name that segment's label value (in `structures`) and layer (in `inputs.layer_of`).
void read_segmentation_input(std::size_t k, const std::filesystem::path& file,
                             std::vector<StructureSpec>& structures, Inputs& inputs) {
  SlicerSegmentation segmentation = read_slicer_segmentation(file);
  for (StructureSpec& s : structures) {
    if (s.input_idx != k) continue;
    if (s.segment.empty()) {
      require(segmentation.layers.size() == 1, file, "structure " + s.name,
              "selects " + s.window_text() + ", but the segmentation has " +
                  std::to_string(segmentation.layers.size()) +
                  " layers, in each of which a label value may stand for another segment: choose the "
                  "segment by name (segment = \"name\" / --segment)");
      continue;
    }
    const SlicerSegment& segment = find_slicer_segment(segmentation.segments, s.segment, file);
    s.lower = s.upper = static_cast<double>(segment.label_value);
    inputs.layer_of[s.name] = segment.layer_idx;
  }
  inputs.label_maps[k] = std::move(segmentation.layers.front());
  inputs.further_layers[k].assign(std::make_move_iterator(segmentation.layers.begin() + 1),
                                  std::make_move_iterator(segmentation.layers.end()));
}

// `image` on the grid `onto`: each voxel takes the value of the source voxel nearest to its centre,
// or `outside` beyond the source (label maps keep integer labels this way).
template <class Pixel>
Image<Pixel> resample_nearest(const Image<Pixel>& image, const ImageGeometry& onto, Pixel outside) {
  Image<Pixel> out;
  out.geometry = onto;
  out.voxels.assign(onto.n_voxels(), outside);
  std::array<std::size_t, 3> source{};
  for (std::size_t k = 0; k < onto.size[2]; ++k) {
    for (std::size_t j = 0; j < onto.size[1]; ++j) {
      for (std::size_t i = 0; i < onto.size[0]; ++i) {
        const auto centre = onto.physical_from_index(
            {static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)});
        if (image.geometry.nearest_voxel(centre, source)) {
          out.voxels[onto.linear_idx(i, j, k)] =
              image.voxels[image.geometry.linear_idx(source[0], source[1], source[2])];
        }
      }
    }
  }
  return out;
}

// Structures chosen by segment name get their segment's label value in `options.structures`.
Inputs read_inputs(SegmentOptions& options) {
  Inputs inputs;
  const std::size_t n = options.input.size();
  inputs.label_maps.resize(n);
  inputs.further_layers.resize(n);
  inputs.volumes.resize(n);
  inputs.is_label_map.assign(n, false);
  std::vector<bool> used(n, false);
  std::vector<bool> by_segment(n, false);
  used[0] = true;  // the first input sets the grid even when no structure is cut from it
  for (const StructureSpec& s : options.structures) {
    used[s.input_idx] = true;
    inputs.is_label_map[s.input_idx] = s.from_label_map;
    if (!s.segment.empty()) by_segment[s.input_idx] = true;
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (!used[k]) continue;
    const std::filesystem::path& file = options.input[k];
    ImageGeometry geometry;
    // A label map that is a Slicer segmentation is read as one, so that its layers are told apart.
    if (by_segment[k] || (inputs.is_label_map[k] && is_slicer_segmentation(file))) {
      read_segmentation_input(k, file, options.structures, inputs);
      geometry = inputs.label_maps[k].geometry;
    } else if (inputs.is_label_map[k]) {
      inputs.label_maps[k] = read_label_map(file);
      geometry = inputs.label_maps[k].geometry;
    } else {
      inputs.volumes[k] = read_volume(file);
      geometry = inputs.volumes[k].geometry;
    }
    if (k == 0) {
      inputs.geometry = geometry;
      continue;
    }
    if (same_grid(geometry, inputs.geometry)) continue;
    Progress::note("segment: " + file.string() + " lies on another grid than " + options.input[0].string() +
                   ": resampled onto it (nearest voxel)");
    if (inputs.is_label_map[k]) {
      inputs.label_maps[k] = resample_nearest<std::int32_t>(inputs.label_maps[k], inputs.geometry, 0);
      for (LabelMap& layer : inputs.further_layers[k])
        layer = resample_nearest<std::int32_t>(layer, inputs.geometry, 0);
    } else {
      const auto lowest = *std::min_element(inputs.volumes[k].voxels.begin(), inputs.volumes[k].voxels.end());
      inputs.volumes[k] = resample_nearest<float>(inputs.volumes[k], inputs.geometry, lowest);
    }
  }
  return inputs;
}

}  // namespace

namespace {

// Unclipped structures first: a clip needs its tissue's mask.
std::vector<const StructureSpec*> clips_last(const std::vector<StructureSpec>& structures) {
  std::vector<const StructureSpec*> order;
  for (const StructureSpec& s : structures) {
    if (!s.clip) order.push_back(&s);
  }
  for (const StructureSpec& s : structures) {
    if (s.clip) order.push_back(&s);
  }
  return order;
}

// One structure's mask and surface (clipped to its tissue's mask when it asks), written to the output
// folder; `masks` holds the masks of the structures done so far.
StructureReport segment_one(const StructureSpec& s, const Inputs& inputs, const SegmentOptions& options,
                            std::map<std::string, Mask>& masks) {
  const std::filesystem::path& input = options.input[s.input_idx];
  const std::string item = "structure " + s.name;
  Mask mask = inputs.is_label_map[s.input_idx]
                  ? segment_structure(inputs.label_map(s), s, options.cleanup, input)
                  : segment_structure(inputs.volumes[s.input_idx], s, options.cleanup, input);
  StructureReport entry;
  entry.name = s.name;
  TriangleMesh surface;
  if (s.clip) {
    entry.n_voxels_before_clip = count_voxels(mask);
    ClippedStructure clipped = clip_structure(mask, masks.at(s.clip->tissue), *s.clip, options.surface, item);
    mask = std::move(clipped.mask);
    surface = std::move(clipped.surface);
    entry.n_open_ends = clipped.n_open_ends;
  } else {
    surface = extract_surface(mask, options.surface, item);
    // The smoothing keeps a structure's volume, and a contour at half a voxel keeps about half of a
    // one-voxel-thin vessel's; a surface holding under a tenth of its mask's volume is a speck that
    // shrank to nothing (a single voxel gave 8 triangles around 1e-10 mm^3), no vessel.
    constexpr double kLeastKeptVolume = 0.1;
    const double mask_mm3 = static_cast<double>(count_voxels(mask)) * inputs.geometry.voxel_volume_mm3();
    const double surface_mm3 = enclosed_volume_mm3(surface);
    require(surface_mm3 >= kLeastKeptVolume * mask_mm3, input, item,
            "its surface encloses " + format_number(surface_mm3) + " mm^3 of the mask's " +
                format_number(mask_mm3) + " mm^3 (" + std::to_string(count_voxels(mask)) +
                " voxels): too small or thin for a surface; a vessel needs a few voxels across");
  }
  write_mask(options.output / (s.name + ".mask.nii.gz"), mask);
  write_surface_stl(options.output / (s.name + ".stl"), surface);
  write_surface_vtp(options.output / (s.name + ".vtp"), surface);
  entry.n_voxels = count_voxels(mask);
  entry.mask_volume_mm3 = static_cast<double>(entry.n_voxels) * inputs.geometry.voxel_volume_mm3();
  entry.surface_volume_mm3 = s.clip ? 0.0 : enclosed_volume_mm3(surface);
  entry.n_triangles = surface.triangles.size();
  entry.euler_characteristic = mesh_topology(surface).euler_characteristic;
  masks.emplace(s.name, std::move(mask));
  return entry;
}

// The first input as a volume for the QC pictures, taken out of `inputs`; a label map's small integers
// are stretched to grey over [0, `label_max`].
Volume take_qc_volume(Inputs& inputs, double& label_max) {
  Volume volume = std::move(inputs.volumes[0]);
  label_max = 1.0;
  if (inputs.is_label_map[0]) {
    const LabelMap& label_map = inputs.label_maps[0];
    for (const std::int32_t value : label_map.voxels)
      label_max = std::max(label_max, static_cast<double>(value));
    volume.geometry = label_map.geometry;
    volume.voxels.assign(label_map.voxels.begin(), label_map.voxels.end());
  }
  return volume;
}

// The QC pictures: through the smallest structure's median voxel, and through the first seed of each
// seeded one.
std::vector<std::filesystem::path> write_qc_pictures(const SegmentOptions& options, const Volume& volume,
                                                     bool labels, double label_max,
                                                     const std::map<std::string, Mask>& masks,
                                                     const ImageGeometry& geometry) {
  std::vector<QcOverlay> overlays;
  for (const StructureSpec& s : options.structures) overlays.push_back({s.name, &masks.at(s.name)});
  const double lo = labels ? 0.0 : options.qc_window_lo;
  const double hi = labels ? label_max : options.qc_window_hi;
  const std::filesystem::path folder = options.output / "qc";
  std::vector<std::filesystem::path> written =
      write_qc_images(folder, "", volume, overlays, qc_crossing_mm(overlays, geometry), lo, hi);
  for (const StructureSpec& s : options.structures) {
    if (s.seeds_mm.empty()) continue;
    for (const auto& file :
         write_qc_images(folder, s.name + "_", volume, overlays, s.seeds_mm.front(), lo, hi)) {
      written.push_back(file);
    }
  }
  return written;
}

// The folder's manifest: options, input hashes, outputs (relative to the folder).
void record_segment_stage(const SegmentOptions& options, const SegmentReport& report,
                          const std::filesystem::path& folder, std::chrono::steady_clock::time_point start) {
  StageRecord record;
  record.stage = "segment";
  record.options = segment_options_json(options);
  record.input_sha256 = hash_inputs(options.input);
  for (const auto& file : report.outputs) {
    record.outputs.push_back(file.lexically_relative(options.output).generic_string());
  }
  record.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  record_standalone_stage(folder, record);
}

}  // namespace

SegmentReport run_segment(const SegmentOptions& requested) {
  const auto start = std::chrono::steady_clock::now();
  requested.check();
  // The output folder is replaced whole: no mask or surface of an earlier run outlives this one.
  OutputFolder folder(requested.output);
  SegmentOptions options = requested;
  options.output = folder.path();
  Inputs inputs = read_inputs(options);
  const ImageGeometry geometry = inputs.geometry;  // a copy: `inputs` is released before the QC pictures
  for (const StructureSpec& s : options.structures) check_structure(s, geometry, options.input[s.input_idx]);

  std::map<std::string, StructureReport> entries;
  std::map<std::string, Mask> masks;
  Progress progress("segment", options.structures.size());
  for (const StructureSpec* structure : clips_last(options.structures)) {
    entries.emplace(structure->name, segment_one(*structure, inputs, options, masks));
    progress.advance();
  }
  progress.finish();

  SegmentReport report;
  for (const StructureSpec& s : options.structures) {
    report.structures.push_back(entries.at(s.name));
    for (const char* suffix : {".mask.nii.gz", ".stl", ".vtp"})
      report.outputs.push_back(options.output / (s.name + suffix));
  }
  if (!options.tissue.empty()) {
    const std::filesystem::path file = options.output / "tissue.ply";
    write_tissue_points_ply(file, tissue_points(masks.at(options.tissue), options.tissue_step));
    report.outputs.push_back(file);
  }
  if (options.qc) {
    const bool labels = inputs.is_label_map[0];
    double label_max = 1.0;
    const Volume volume = take_qc_volume(inputs, label_max);
    inputs = Inputs{};
    for (const auto& file : write_qc_pictures(options, volume, labels, label_max, masks, geometry)) {
      report.outputs.push_back(file);
    }
  }
  for (std::filesystem::path& file : report.outputs)
    file = requested.output / file.lexically_relative(folder.path());
  record_segment_stage(requested, report, folder.path(), start);
  folder.commit();
  return report;
}

}  // namespace hepaflow
