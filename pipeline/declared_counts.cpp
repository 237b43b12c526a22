#include "pipeline/declared_counts.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdint>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "pipeline/error.h"

namespace hepaflow {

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

namespace {

constexpr const char* kWrongCount = " (truncated file, or a wrong count in the header)";

std::string file_bytes(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(file, "", "cannot open for reading");
  std::string bytes(static_cast<std::size_t>(std::filesystem::file_size(file)), '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  bytes.resize(static_cast<std::size_t>(in.gcount()));
  return bytes;
}

// A word of the file for a message: binary bytes shown as '?', at most 24 characters.
std::string printable(std::string_view word) {
  std::string text(word.substr(0, 24));
  for (char& c : text) {
    if (std::isprint(static_cast<unsigned char>(c)) == 0) c = '?';
  }
  return text + (word.size() > 24 ? "..." : "");
}

bool is_number(std::string_view word) {
  double value = 0.0;
  const auto [end, error] = std::from_chars(word.data(), word.data() + word.size(), value);
  return !word.empty() && end == word.data() + word.size() &&
         (error == std::errc() || error == std::errc::result_out_of_range);
}

// --- PLY -----------------------------------------------------------------------------------------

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
      // A file cut inside its last value is truncated, not corrupt.
      if (!next_token(token) || (at_end() && !is_number(token))) return false;
      if (property.list_count_bytes == 0) {
        require_number(file, element, instance_idx, token);
        continue;
      }
      std::uint64_t n_items = 0;
      const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), n_items);
      require(error == std::errc() && end == token.data() + token.size(), file,
              "element " + element.name + " " + std::to_string(instance_idx),
              "list length '" + printable(token) + "' is not a non-negative integer");
      for (std::uint64_t item_idx = 0; item_idx < n_items; ++item_idx) {
        if (!next_token(token) || (at_end() && !is_number(token))) return false;
        require_number(file, element, instance_idx, token);
      }
    }
    return true;
  }

 private:
  // A value that is no number (NUL bytes, bytes of another file), which the readers do not refuse.
  static void require_number(const std::filesystem::path& file, const PlyElement& element,
                             std::uint64_t instance_idx, std::string_view token) {
    if (is_number(token)) return;
    throw Error(file, "element " + element.name + " " + std::to_string(instance_idx),
                "value '" + printable(token) + "' is not a number");
  }

  bool at_end() const { return bytes_.find_first_not_of(" \t\r\n\f\v", position_) == std::string::npos; }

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

}  // namespace

void check_ply_element_counts(const std::filesystem::path& file) {
  const std::string bytes = file_bytes(file);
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
                      (ascii ? ascii_line_summary(bytes, *layout) : std::string()) + kWrongCount);
    }
  }
}

// --- legacy VTK ----------------------------------------------------------------------------------

namespace {

std::string upper(std::string_view word) {
  std::string text(word);
  for (char& c : text) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return text;
}

std::optional<std::uint64_t> parse_count(const std::string& word) {
  std::uint64_t value = 0;
  const auto [end, error] = std::from_chars(word.data(), word.data() + word.size(), value);
  if (error != std::errc() || end != word.data() + word.size()) return std::nullopt;
  return value;
}

// Bytes of one binary value of a legacy VTK data type; 0 for one this walk does not know (bit).
std::size_t vtk_type_bytes(const std::string& type) {
  static const std::map<std::string, std::size_t> kBytes = {
      {"UNSIGNED_CHAR", 1}, {"CHAR", 1},         {"UNSIGNED_SHORT", 2}, {"SHORT", 2},
      {"UNSIGNED_INT", 4},  {"INT", 4},          {"UNSIGNED_LONG", 8},  {"LONG", 8},
      {"FLOAT", 4},         {"DOUBLE", 8},       {"VTKIDTYPE", 4},      {"VTKTYPEINT8", 1},
      {"VTKTYPEUINT8", 1},  {"VTKTYPEINT16", 2}, {"VTKTYPEUINT16", 2},  {"VTKTYPEINT32", 4},
      {"VTKTYPEUINT32", 4}, {"VTKTYPEINT64", 8}, {"VTKTYPEUINT64", 8}};
  const auto it = kBytes.find(upper(type));
  return it == kBytes.end() ? 0 : it->second;
}

// The body of a legacy VTK file below its three header lines: keyword lines, each followed by the
// values it declares, as ASCII numbers or big-endian binary values.
class LegacyVtkBody {
 public:
  LegacyVtkBody(const std::string& bytes, std::size_t offset, bool binary)
      : bytes_(bytes), position_(offset), binary_(binary) {}

  // The words of the next keyword line ("POINTS", "1124", "float"); none at the end of the file.
  std::vector<std::string> keyword_line() {
    skip_space();
    const std::size_t end = std::min(bytes_.find('\n', position_), bytes_.size());
    std::istringstream line(bytes_.substr(position_, end - position_));
    position_ = std::min(end + 1, bytes_.size());  // binary values start right after the newline
    std::vector<std::string> words;
    for (std::string word; line >> word;) words.push_back(word);
    return words;
  }

  // Skips up to `n` values of `value_bytes` each (binary) or up to `n` numbers (ASCII, up to the next
  // word that is not one); returns how many there were.
  std::uint64_t skip_values(std::uint64_t n, std::size_t value_bytes) {
    if (binary_) {
      const std::uint64_t n_whole = std::min<std::uint64_t>(n, (bytes_.size() - position_) / value_bytes);
      position_ += n_whole * value_bytes;
      return n_whole;
    }
    std::uint64_t found = 0;
    while (found < n && next_number()) ++found;
    return found;
  }

  // ASCII: the next word, left in place; "" at the end, for the last word of the file (cut inside
  // it, perhaps), and in binary files.
  std::string peek_word() {
    if (binary_) return "";
    skip_space();
    std::size_t end = position_;
    while (end < bytes_.size() && std::isspace(static_cast<unsigned char>(bytes_[end])) == 0) ++end;
    if (bytes_.find_first_not_of(" \t\r\n\f\v", end) == std::string::npos) return "";
    return bytes_.substr(position_, end - position_);
  }

  // A cell's number of points (a 4-byte integer in binary); none where the values have run out.
  std::optional<std::uint64_t> cell_size(const std::filesystem::path& file, const std::string& section) {
    if (binary_) {
      if (bytes_.size() - position_ < 4) return std::nullopt;
      std::uint32_t value = 0;
      for (int b = 0; b < 4; ++b) value = (value << 8) | static_cast<unsigned char>(bytes_[position_++]);
      return value;
    }
    skip_space();
    const std::size_t start = position_;
    if (!next_number()) return std::nullopt;
    const std::string word = bytes_.substr(start, position_ - start);
    const std::optional<std::uint64_t> size = parse_count(word);
    require(size.has_value(), file, section,
            "cell size '" + printable(word) + "' is not a non-negative integer");
    return size;
  }

 private:
  void skip_space() {
    while (position_ < bytes_.size() && std::isspace(static_cast<unsigned char>(bytes_[position_])) != 0)
      ++position_;
  }

  // Moves past the next word if it is a number ("nan" and "inf" are; a keyword is not).
  bool next_number() {
    skip_space();
    std::size_t end = position_;
    while (end < bytes_.size() && std::isspace(static_cast<unsigned char>(bytes_[end])) == 0) ++end;
    if (!is_number(std::string_view(bytes_).substr(position_, end - position_))) return false;
    position_ = end;
    return true;
  }

  const std::string& bytes_;
  std::size_t position_;
  bool binary_;
};

struct LegacyVtkHeader {
  double version = 0.0;
  bool binary = false;
  std::size_t body_offset = 0;
};

// The three header lines (magic and version, title, ASCII or BINARY); none when they are not those of
// a legacy VTK file, which VTK's reader then refuses.
std::optional<LegacyVtkHeader> parse_legacy_vtk_header(const std::string& bytes) {
  LegacyVtkHeader header;
  std::size_t line_start = 0;
  std::vector<std::string> lines;
  while (lines.size() < 3) {
    const std::size_t line_end = bytes.find('\n', line_start);
    if (line_end == std::string::npos) return std::nullopt;
    lines.push_back(bytes.substr(line_start, line_end - line_start));
    line_start = line_end + 1;
  }
  const std::string magic = "# vtk DataFile Version ";
  if (lines[0].rfind(magic, 0) != 0) return std::nullopt;
  std::istringstream(lines[0].substr(magic.size())) >> header.version;
  std::istringstream format_line(lines[2]);
  std::string format;
  format_line >> format;
  format = upper(format);
  if (format != "ASCII" && format != "BINARY") return std::nullopt;
  header.binary = format == "BINARY";
  header.body_offset = line_start;
  return header;
}

bool is_cell_section(const std::string& keyword) {
  return keyword == "VERTICES" || keyword == "LINES" || keyword == "POLYGONS" || keyword == "TRIANGLE_STRIPS";
}

class LegacyVtkWalk {
 public:
  LegacyVtkWalk(const std::filesystem::path& file, const std::string& bytes, const LegacyVtkHeader& header)
      : file_(file), header_(header), body_(bytes, header.body_offset, header.binary) {}

  void run() {
    const std::vector<std::string> dataset = body_.keyword_line();
    if (dataset.size() < 2 || upper(dataset[0]) != "DATASET" || upper(dataset[1]) != "POLYDATA") return;
    std::string previous = "DATASET";
    for (std::vector<std::string> words = body_.keyword_line(); !words.empty();
         words = body_.keyword_line()) {
      const std::string keyword = upper(words[0]);
      if (keyword == "METADATA") return;  // VTK reads it itself (key-value information, no counts)
      if (keyword == "POINT_DATA" || keyword == "CELL_DATA") {
        attribute_tuples_ = words.size() >= 2 ? parse_count(words[1]) : std::nullopt;
        if (!attribute_tuples_) return;
        attribute_owner_ = keyword;
        previous = keyword;
        continue;
      }
      if (keyword == "FIELD" || (attribute_tuples_ && is_attribute_section(keyword))) {
        if (!(keyword == "FIELD" ? field(words) : attribute(keyword, words))) return;
        previous = (attribute_tuples_ ? attribute_owner_ + " " : std::string()) + keyword;
        continue;
      }
      if (keyword != "POINTS" && !is_cell_section(keyword)) {
        throw Error(file_, previous,
                    (is_number(words[0])
                         ? "holds more values than its header line declares ('" + printable(words[0]) +
                               "' follows them)"
                         : "is followed by '" + printable(words[0]) + "' where a section keyword belongs") +
                        ": a wrong count in the header, or a corrupt file");
      }
      const bool known = keyword == "POINTS" ? points(words) : cells(keyword, words);
      if (!known) return;
      previous = keyword;
    }
  }

 private:
  // POINTS n type: 3n values.
  bool points(const std::vector<std::string>& words) {
    const std::optional<std::uint64_t> n_points = words.size() >= 3 ? parse_count(words[1]) : std::nullopt;
    const std::size_t value_bytes = words.size() >= 3 ? vtk_type_bytes(words[2]) : 0;
    if (!n_points || value_bytes == 0) return false;
    const std::uint64_t n_wanted = 3 * std::min(*n_points, std::numeric_limits<std::uint64_t>::max() / 3);
    const std::uint64_t n_values = body_.skip_values(n_wanted, value_bytes);
    if (n_values < n_wanted) require_values_end_cleanly("POINTS");
    require(n_values == n_wanted && n_wanted / 3 == *n_points, file_, "POINTS",
            "the header declares " + std::to_string(*n_points) + " points, the file holds " +
                std::to_string(n_values / 3) + kWrongCount);
    return true;
  }

  // Files before version 5: "POLYGONS n size", then n cells of a size and that many point ids, size
  // values in all (4-byte integers in binary). From version 5: "POLYGONS n_offsets n_connectivity",
  // then an OFFSETS and a CONNECTIVITY array of those lengths.
  bool cells(const std::string& keyword, const std::vector<std::string>& words) {
    const std::optional<std::uint64_t> first = words.size() >= 3 ? parse_count(words[1]) : std::nullopt;
    const std::optional<std::uint64_t> second = words.size() >= 3 ? parse_count(words[2]) : std::nullopt;
    if (!first || !second) return false;
    if (header_.version >= 5.0) return cell_arrays(keyword, *first, *second);
    const std::string name = lower_name(keyword);
    std::uint64_t n_values = 0;
    for (std::uint64_t cell_idx = 0; cell_idx < *first; ++cell_idx) {
      const std::optional<std::uint64_t> size = body_.cell_size(file_, keyword);
      const bool complete = size && body_.skip_values(*size, 4) == *size;
      if (!complete) require_values_end_cleanly(keyword);
      require(complete, file_, keyword,
              "the header declares " + std::to_string(*first) + " " + name + ", the file holds " +
                  std::to_string(cell_idx) + kWrongCount);
      n_values += 1 + *size;
    }
    require(n_values == *second, file_, keyword,
            "the header declares " + std::to_string(*first) + " " + name + " in " + std::to_string(*second) +
                " values, the cells hold " + std::to_string(n_values) + " (a wrong count in the header)");
    return true;
  }

  bool cell_arrays(const std::string& keyword, std::uint64_t n_offsets, std::uint64_t n_connectivity) {
    for (const auto& [array, n_declared] :
         {std::pair<std::string, std::uint64_t>{"OFFSETS", n_offsets},
          std::pair<std::string, std::uint64_t>{"CONNECTIVITY", n_connectivity}}) {
      const std::vector<std::string> words = body_.keyword_line();
      require(!words.empty() && upper(words[0]) == array, file_, keyword,
              "the " + array + " array its header line announces is missing" + kWrongCount);
      const std::size_t value_bytes = words.size() >= 2 ? vtk_type_bytes(words[1]) : 0;
      if (value_bytes == 0) return false;
      require_values(std::string(keyword).append(" ").append(array), n_declared, value_bytes);
    }
    return true;
  }

  static bool is_attribute_section(const std::string& keyword) {
    return keyword == "SCALARS" || keyword == "COLOR_SCALARS" || keyword == "LOOKUP_TABLE" ||
           keyword == "VECTORS" || keyword == "NORMALS" || keyword == "TEXTURE_COORDINATES" ||
           keyword == "TENSORS" || keyword == "TENSORS6";
  }

  // `n_declared` values of `value_bytes` each (binary) must follow for `section`.
  void require_values(const std::string& section, std::uint64_t n_declared, std::size_t value_bytes) {
    const std::uint64_t n_found = body_.skip_values(n_declared, value_bytes);
    if (n_found < n_declared) require_values_end_cleanly(section);
    require(n_found == n_declared, file_, section,
            "the header declares " + std::to_string(n_declared) + " values, the file holds " +
                std::to_string(n_found) + kWrongCount);
  }

  // A point or cell attribute: `n` tuples of as many components as its header line says (VTK's
  // reader fills a short array with zeros: a centerline's radii cut short were read as half of them
  // 0). Colours and lookup tables are unsigned chars in binary files. False for a layout this walk
  // does not model, which VTK then reads itself.
  bool attribute(const std::string& keyword, const std::vector<std::string>& words) {
    const std::uint64_t n = *attribute_tuples_;
    const std::string section = attribute_owner_ + " " + keyword + (words.size() >= 2 ? " " + words[1] : "");
    const auto count_at = [&](std::size_t idx) {
      return words.size() > idx ? parse_count(words[idx]) : std::nullopt;
    };
    const auto type_at = [&](std::size_t idx) { return words.size() > idx ? vtk_type_bytes(words[idx]) : 0; };
    const auto multiply = [](std::uint64_t a, std::uint64_t b) -> std::optional<std::uint64_t> {
      if (b != 0 && a > std::numeric_limits<std::uint64_t>::max() / b) return std::nullopt;
      return a * b;
    };
    std::optional<std::uint64_t> n_values;
    std::size_t value_bytes = 0;
    if (keyword == "SCALARS") {
      const std::optional<std::uint64_t> components = words.size() >= 4 ? count_at(3) : 1;
      value_bytes = type_at(2);
      // A LOOKUP_TABLE line always follows, naming the table (text, also in binary files).
      const std::vector<std::string> table = body_.keyword_line();
      if (table.empty() || upper(table[0]) != "LOOKUP_TABLE" || !components) return false;
      n_values = multiply(n, *components);
    } else if (keyword == "COLOR_SCALARS" || keyword == "LOOKUP_TABLE") {
      const std::optional<std::uint64_t> per = count_at(2);
      if (!per) return false;
      n_values = keyword == "COLOR_SCALARS" ? multiply(n, *per) : multiply(*per, 4);
      value_bytes = 1;
    } else if (keyword == "TEXTURE_COORDINATES") {
      const std::optional<std::uint64_t> dimension = count_at(2);
      if (!dimension) return false;
      n_values = multiply(n, *dimension);
      value_bytes = type_at(3);
    } else {
      const std::uint64_t per = keyword == "TENSORS" ? 9 : keyword == "TENSORS6" ? 6 : 3;
      n_values = multiply(n, per);
      value_bytes = type_at(2);
    }
    if (!n_values || value_bytes == 0) return false;
    require_values(section, *n_values, value_bytes);
    return true;
  }

  // FIELD name n, then n arrays of "name components tuples type" and their values.
  bool field(const std::vector<std::string>& words) {
    const std::optional<std::uint64_t> n_arrays = words.size() >= 3 ? parse_count(words[2]) : std::nullopt;
    if (!n_arrays) return false;
    for (std::uint64_t array_idx = 0; array_idx < *n_arrays; ++array_idx) {
      const std::vector<std::string> array = body_.keyword_line();
      if (array.size() < 4) return false;
      const std::optional<std::uint64_t> components = parse_count(array[1]);
      const std::optional<std::uint64_t> tuples = parse_count(array[2]);
      const std::size_t value_bytes = vtk_type_bytes(array[3]);
      if (!components || !tuples || value_bytes == 0 ||
          (*tuples != 0 && *components > std::numeric_limits<std::uint64_t>::max() / *tuples))
        return false;
      require_values("FIELD " + words[1] + " " + array[0], *components * *tuples, value_bytes);
    }
    return true;
  }

  // Values of `section` that stop short must stop at the end of the file or at a keyword (a count in
  // the header too large); a word that is neither is a corrupt value, said as such.
  void require_values_end_cleanly(const std::string& section) {
    const std::string word = body_.peek_word();
    const bool keyword = std::all_of(word.begin(), word.end(), [](char c) {
      return std::isalpha(static_cast<unsigned char>(c)) != 0 || c == '_';
    });
    require(keyword, file_, section, "value '" + printable(word) + "' is not a number (a corrupt file)");
  }

  static std::string lower_name(const std::string& keyword) {
    std::string name = keyword;
    for (char& c : name) c = c == '_' ? ' ' : static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return name;
  }

  const std::filesystem::path& file_;
  LegacyVtkHeader header_;
  LegacyVtkBody body_;
  std::optional<std::uint64_t> attribute_tuples_;  // after POINT_DATA n or CELL_DATA n
  std::string attribute_owner_;
};

}  // namespace

void check_legacy_vtk_counts(const std::filesystem::path& file) {
  const std::string bytes = file_bytes(file);
  const std::optional<LegacyVtkHeader> header = parse_legacy_vtk_header(bytes);
  if (header) LegacyVtkWalk(file, bytes, *header).run();
}

}  // namespace hepaflow
