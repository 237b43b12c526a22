#include "interop/convert.h"

#include "interop/format_hepaflow.h"
#include "interop/format_olufsen.h"
#include "interop/format_openbf.h"
#include "interop/format_simvascular.h"
#include "interop/format_svonedsolver.h"
#include "pipeline/error.h"
#include "pipeline/options.h"
#include "pipeline/progress.h"

namespace hepaflow::interop {

// The format table: one row per format, each row's reader and writer in interop/format_<name>.cpp.
const std::vector<Format>& all_formats() {
  static const std::vector<Format> kFormats = {
      hepaflow_format(), olufsen_format(),     svonedsolver_format(),
      openbf_format(),   simvascular_format(), vmtk_format(),
  };
  return kFormats;
}

const Format& find_format(const std::string& name) {
  std::string known;
  for (const Format& format : all_formats()) {
    if (format.name == name) return format;
    known += (known.empty() ? "" : ", ") + format.name;
  }
  throw Error("convert: unknown format '" + name + "' (known: " + known + ")");
}

void ConvertOptions::check() const {
  require_option(!from.empty(), "from", "is required");
  require_option(!to.empty(), "to", "is required");
  require_option(!input.empty(), "input", "is required (the file or folder to convert)");
  require_option(!output.empty(), "output", "is required");
}

std::string notes_as_comment(const std::vector<std::string>& notes, const std::string& prefix) {
  std::string text;
  for (const std::string& note : notes) text += prefix + note + "\n";
  return text;
}

std::vector<std::filesystem::path> convert(const ConvertOptions& options) {
  options.check();
  const Format& from = find_format(options.from);
  const Format& to = find_format(options.to);
  require(static_cast<bool>(from.read), "convert: format '" + from.name + "' cannot be read (export only)");
  require(static_cast<bool>(to.write), "convert: format '" + to.name + "' cannot be written (import only)");
  require(std::filesystem::exists(options.input), options.input, "", "does not exist");
  Model model = from.read(options.input);
  if (!options.params.empty()) {
    model.params = solver::read_parameters(options.params);
    model.has_params = true;
    model.notes.push_back("parameters taken from " + options.params.string() + " (--params)");
  }
  if (!options.inflow.empty()) model.inflow = solver::read_inflow_samples(options.inflow);
  // What was read is checked as `solve` would check it, before anything is written: a reader takes
  // what its format holds (a 1e300, a NaN, a file cut short), and a converted case must not fail only
  // later, in another tool.
  validate_network(model.network, options.input);
  const std::filesystem::path& params_source = options.params.empty() ? options.input : options.params;
  model.params.check(params_source);
  if (model.inflow) {
    const std::filesystem::path& inflow_source = options.inflow.empty() ? options.input : options.inflow;
    const std::vector<double>& t_s = model.inflow->t_s;
    const double period_s = model.has_params || t_s.empty() ? model.params.flow.period_s : t_s.back();
    solver::InflowWaveform(model.inflow->t_s, model.inflow->q_ml_per_s, period_s, inflow_source);
  }
  std::vector<std::string> notes = model.notes;
  std::vector<std::filesystem::path> written = to.write(model, options.output, notes);
  for (const std::string& note : notes) Progress::note("convert: note: " + note);
  for (const std::filesystem::path& file : written) Progress::note("convert: wrote " + file.string());
  return written;
}

}  // namespace hepaflow::interop
