#include "pipeline/csv.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <sstream>
#include <string_view>
#include <system_error>

#include "pipeline/atomic_file.h"
#include "pipeline/error.h"

namespace hepaflow {
namespace {

// Written by write_csv before the header and checked by read_csv: a table cut short at a line
// boundary reads as a whole one otherwise (a terminal file losing half its outlets, say).
constexpr const char* kRowsComment = "# rows: ";

std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) {
    const auto first = field.find_first_not_of(" \t\r");
    const auto last = field.find_last_not_of(" \t\r");
    fields.push_back(first == std::string::npos ? "" : field.substr(first, last - first + 1));
  }
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

// A finite number. strtod also reads "nan", "inf" and "infinity" in any case; no table of hepaflow
// (inflows, terminals, tissue points, results) has a meaning for them, and a NaN passed on silently
// poisons every sum it enters, so they are refused here, once, for every reader.
double parse_number(const std::string& field, const std::filesystem::path& file, const std::string& item) {
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(field.c_str(), &end);
  if (field.empty() || end != field.c_str() + field.size() || errno == ERANGE)
    throw Error(file, item, "not a number: '" + field + "'");
  if (!std::isfinite(value))
    throw Error(file, item, "'" + field + "' is not finite (a finite number is needed)");
  return value;
}

}  // namespace

std::size_t CsvTable::column(const std::string& name, const std::filesystem::path& file) const {
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (header[i] == name) return i;
  }
  throw Error(file, "header", "no column '" + name + "'");
}

std::vector<double> CsvTable::column_values(const std::string& name,
                                            const std::filesystem::path& file) const {
  const std::size_t column_idx = column(name, file);
  std::vector<double> values;
  values.reserve(rows.size());
  for (const auto& row : rows) values.push_back(row[column_idx]);
  return values;
}

CsvTable read_csv(const std::filesystem::path& file) {
  std::istringstream in(read_text_file(file));
  CsvTable table;
  std::string line;
  std::size_t line_number = 0;
  std::optional<std::size_t> declared_rows;
  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.starts_with(kRowsComment)) {
      const std::string count = line.substr(std::string_view(kRowsComment).size());
      std::size_t n = 0;
      const auto [end, error] = std::from_chars(count.data(), count.data() + count.size(), n);
      if (error == std::errc() && end == count.data() + count.size()) declared_rows = n;
    }
    if (line.find_first_not_of(" \t") == std::string::npos || line[0] == '#') continue;
    std::vector<std::string> fields = split_fields(line);
    if (table.header.empty()) {
      table.header = std::move(fields);
      continue;
    }
    const std::string item = "line " + std::to_string(line_number);
    if (fields.size() != table.header.size()) {
      throw Error(file, item,
                  "has " + std::to_string(fields.size()) + " fields, the header has " +
                      std::to_string(table.header.size()));
    }
    std::vector<double> row;
    row.reserve(fields.size());
    for (std::size_t i = 0; i < fields.size(); ++i) {
      row.push_back(parse_number(fields[i], file, item + ", column " + table.header[i]));
    }
    table.rows.push_back(std::move(row));
  }
  if (table.header.empty()) throw Error(file, "", "empty file (no header line)");
  if (table.rows.empty()) throw Error(file, "", "no data rows");
  if (declared_rows && *declared_rows != table.rows.size()) {
    throw Error(file, "rows",
                "the file declares " + std::to_string(*declared_rows) + " data rows ('" + kRowsComment +
                    std::to_string(*declared_rows) + "') and holds " + std::to_string(table.rows.size()) +
                    ": truncated? (if rows were removed on purpose, remove that line too)");
  }
  return table;
}

void write_csv(const std::filesystem::path& file, const CsvTable& table,
               const std::vector<std::string>& comments) {
  write_stream_atomically(file, [&](std::ostream& out) {
    for (const std::string& comment : comments) out << "# " << comment << '\n';
    out << kRowsComment << table.rows.size() << '\n';
    for (std::size_t i = 0; i < table.header.size(); ++i) out << (i ? "," : "") << table.header[i];
    out << '\n';
    out.precision(10);
    for (const auto& row : table.rows) {
      for (std::size_t i = 0; i < row.size(); ++i) out << (i ? "," : "") << row[i];
      out << '\n';
    }
  });
}

}  // namespace hepaflow
