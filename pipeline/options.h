// Options declared once. Every stage's options struct lists its fields in one member template:
//
//   struct SolveOptions {
//     double points_per_cm = 10.0;  // grid resolution
//     template <class Fields> void fields(Fields& f) {
//       f("points_per_cm", points_per_cm, "grid points per centimetre of vessel length");
//     }
//     void check() const;  // throws hepaflow::Error on a bad value
//   };
//
// From that one list come the command-line flags (`--points-per-cm`, with help text and default), the
// case-file schema (key `points_per_cm`, unknown keys reported by name, wrong types named) and the
// JSON written into the manifest. Enumerations are declared with `enum_names(E)` found by argument-
// dependent lookup, returning pairs {value, "name"}; their help lists the names automatically.
#pragma once

#include <CLI/CLI.hpp>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <system_error>
#include <toml.hpp>
#include <type_traits>
#include <vector>

#include "pipeline/error.h"

namespace hepaflow {

// A bad option value, found by an options struct's check(). The option is named by its key as
// declared in fields(), and `{key}` in the problem names another option; the boundary that knows
// where the values came from names them as the user wrote them: as flags (`--step-mm`) on a command
// line, as keys of the case file's section (`case.toml: centerlines.step_mm`) in `hepaflow run`.
class OptionError : public Error {
 public:
  OptionError(const std::string& key, const std::string& problem);

  const std::string& key() const { return item(); }
  // The same error with every option written as a command-line flag.
  Error as_flags() const;
  // The same error with every option written as a key of `section` in `file`.
  Error in_file(const std::filesystem::path& file, const std::string& section) const;
};

// Throws OptionError(key, problem) unless `condition` holds.
inline void require_option(bool condition, const std::string& key, const std::string& problem) {
  if (!condition) throw OptionError(key, problem);
}

namespace options_detail {

template <class T>
struct is_vector : std::false_type {};
template <class T>
struct is_vector<std::vector<T>> : std::true_type {};
template <class T>
struct is_optional : std::false_type {};
template <class T>
struct is_optional<std::optional<T>> : std::true_type {};

inline std::string flag_name(const std::string& key) {
  std::string flag = "--" + key;
  for (char& c : flag) {
    if (c == '_') c = '-';
  }
  return flag;
}

template <class E>
std::map<std::string, E> enum_map() {
  std::map<std::string, E> names;
  for (const auto& [value, name] : enum_names(E{})) names.emplace(name, value);
  return names;
}

template <class E>
std::string enum_name(E value) {
  for (const auto& [v, name] : enum_names(E{})) {
    if (v == value) return name;
  }
  return "?";
}

template <class T>
struct is_floating_option : std::is_floating_point<T> {};
template <class T>
struct is_floating_option<std::vector<T>> : std::is_floating_point<T> {};
template <class T>
struct is_floating_option<std::optional<T>> : std::is_floating_point<T> {};

// Every number an option takes is finite: inf passes most range checks (inf > 0) and then overflows a
// size or never ends a loop, far from the option that caused it.
inline std::string non_finite_problem(double value) {
  return std::isfinite(value) ? std::string() : "must be a finite number, got " + std::to_string(value);
}

// The command-line side: a validator of each number given to a flag. It throws OptionError (exit 1,
// the flag named) rather than returning CLI11's message, so that a non-finite value reads like every
// other bad value.
inline CLI::Validator finite_number_validator(const std::string& key) {
  return CLI::Validator(
      [key](std::string& text) {
        char* end = nullptr;
        const double value = std::strtod(text.c_str(), &end);
        if (end != text.c_str() && *end == '\0' && !std::isfinite(value))
          throw OptionError(key, "must be a finite number, got '" + text + "'");
        return std::string();
      },
      "", "finite");
}

// An integer flag's text that overflows its type is refused: CLI11 saturates it silently (a seed of
// 99999999999999999999 ran as 18446744073709551615).
template <class Integer>
CLI::Validator integer_range_validator(const std::string& key) {
  return CLI::Validator(
      [key](std::string& text) {
        Integer value{};
        const char* first = text.data() + (text.starts_with('+') ? 1 : 0);
        const auto [end, error] = std::from_chars(first, text.data() + text.size(), value);
        if (error == std::errc::result_out_of_range) {
          throw OptionError(key, "must be an integer between " +
                                     std::to_string(std::numeric_limits<Integer>::min()) + " and " +
                                     std::to_string(std::numeric_limits<Integer>::max()) + ", got '" + text +
                                     "'");
        }
        return std::string();
      },
      "", "integer range");
}

struct CliBinder {
  CLI::App& app;

  template <class T>
  void operator()(const std::string& key, T& field, const std::string& help) {
    const std::string flag = flag_name(key);
    if constexpr (std::is_same_v<T, bool>) {
      app.add_flag(flag, field, help + (field ? " (default: on; " + flag + "=false turns off)" : ""));
    } else if constexpr (std::is_enum_v<T>) {
      app.add_option(flag, field, help)
          ->transform(CLI::CheckedTransformer(enum_map<T>(), CLI::ignore_case))
          ->default_str(enum_name(field));
    } else if constexpr (is_vector<T>::value) {
      check_finite(app.add_option(flag, field, help)->delimiter(','), key, field);
    } else if constexpr (is_optional<T>::value) {
      check_finite(app.add_option(flag, field, help), key, field);
    } else {
      check_finite(app.add_option(flag, field, help)->capture_default_str(), key, field);
    }
  }

  template <class T>
  static void check_finite(CLI::Option* option, const std::string& key, const T& /*field*/) {
    if constexpr (is_floating_option<T>::value) option->check(finite_number_validator(key));
    if constexpr (std::is_integral_v<T>) option->check(integer_range_validator<T>(key));
  }
};

// Reads one value of type T from a TOML node, or throws an Error naming the file and the key.
template <class T>
T toml_to(const toml::value& node, const std::filesystem::path& file, const std::string& item,
          const std::filesystem::path& base_dir) {
  try {
    if constexpr (std::is_same_v<T, bool>) {
      return node.as_boolean();
    } else if constexpr (std::is_floating_point_v<T>) {
      if (node.is_integer()) return static_cast<T>(node.as_integer());
      return static_cast<T>(node.as_floating());
    } else if constexpr (std::is_integral_v<T>) {
      return static_cast<T>(node.as_integer());
    } else if constexpr (std::is_same_v<T, std::string>) {
      return node.as_string().str;
    } else if constexpr (std::is_same_v<T, std::filesystem::path>) {
      const std::filesystem::path path = node.as_string().str;
      return path.is_relative() ? base_dir / path : path;
    } else if constexpr (std::is_enum_v<T>) {
      const std::string name = node.as_string().str;
      const auto names = enum_map<T>();
      const auto found = names.find(name);
      if (found == names.end()) {
        std::string known;
        for (const auto& entry : names) known += (known.empty() ? "" : ", ") + entry.first;
        throw Error(file, item, "unknown value '" + name + "' (expected one of: " + known + ")");
      }
      return found->second;
    } else if constexpr (is_vector<T>::value) {
      T values;
      std::size_t index = 0;
      for (const toml::value& element : node.as_array()) {
        values.push_back(toml_to<typename T::value_type>(
            element, file, item + "[" + std::to_string(index++) + "]", base_dir));
      }
      return values;
    } else if constexpr (is_optional<T>::value) {
      return toml_to<typename T::value_type>(node, file, item, base_dir);
    } else {
      static_assert(sizeof(T) == 0, "option type not supported by the case-file reader");
    }
  } catch (const toml::type_error&) {
    std::ostringstream type;
    type << node.type();
    throw Error(file, item, "wrong type (" + type.str() + ")");
  }
}

struct TomlReader {
  const toml::table& table;
  const std::filesystem::path& file;
  const std::string& section;
  const std::filesystem::path& base_dir;
  std::set<std::string> known;

  template <class T>
  void operator()(const std::string& key, T& field, const std::string& /*help*/) {
    known.insert(key);
    const auto found = table.find(key);
    if (found == table.end()) return;
    const std::string item = section.empty() ? key : section + "." + key;
    field = toml_to<T>(found->second, file, item, base_dir);
    if constexpr (is_floating_option<T>::value) require_finite(field, item);
  }

  void require_finite(double value, const std::string& item) const {
    const std::string problem = non_finite_problem(value);
    if (!problem.empty()) throw Error(file, item, problem);
  }
  template <class V>
  void require_finite(const std::vector<V>& values, const std::string& item) const {
    for (std::size_t i = 0; i < values.size(); ++i)
      require_finite(values[i], item + "[" + std::to_string(i) + "]");
  }
  template <class V>
  void require_finite(const std::optional<V>& value, const std::string& item) const {
    if (value) require_finite(*value, item);
  }
};

template <class T>
nlohmann::json to_json_value(const T& value) {
  if constexpr (std::is_enum_v<T>) {
    return enum_name(value);
  } else if constexpr (std::is_same_v<T, std::filesystem::path>) {
    return value.string();
  } else if constexpr (is_vector<T>::value) {
    nlohmann::json array = nlohmann::json::array();
    for (const auto& element : value) array.push_back(to_json_value(element));
    return array;
  } else if constexpr (is_optional<T>::value) {
    return value ? to_json_value(*value) : nlohmann::json(nullptr);
  } else {
    return value;
  }
}

struct JsonWriter {
  nlohmann::json& json;
  template <class T>
  void operator()(const std::string& key, const T& field, const std::string& /*help*/) {
    json[key] = to_json_value(field);
  }
};

}  // namespace options_detail

// Rejects a key of `table` that is not in `known`, naming it (as `section.key` in `file`) and
// listing the known ones.
void require_known_keys(const toml::table& table, const std::set<std::string>& known,
                        const std::filesystem::path& file, const std::string& section);

// Adds one command-line option per declared field to `app`.
template <class Options>
void add_cli_options(CLI::App& app, Options& options) {
  options_detail::CliBinder binder{app};
  options.fields(binder);
}

// Sets the fields named in `table` (one section of a case or parameter file). An unknown key is an
// Error naming it and listing the known ones; relative paths are taken relative to `base_dir`.
template <class Options>
void read_options(const toml::table& table, Options& options, const std::filesystem::path& file,
                  const std::string& section, const std::filesystem::path& base_dir) {
  options_detail::TomlReader reader{table, file, section, base_dir, {}};
  options.fields(reader);
  require_known_keys(table, reader.known, file, section);
}

// The resolved options as JSON, for the manifest.
template <class Options>
nlohmann::json options_to_json(Options options) {
  nlohmann::json json = nlohmann::json::object();
  options_detail::JsonWriter writer{json};
  options.fields(writer);
  return json;
}

// Parses a TOML file, turning toml11's exceptions into an Error naming the file.
toml::value parse_toml_file(const std::filesystem::path& file);

// The sub-table `key` of `table` (or an empty table when absent); an Error if it is not a table.
const toml::table& toml_section(const toml::table& table, const std::string& key,
                                const std::filesystem::path& file);

}  // namespace hepaflow
