#include "pipeline/command.h"

#include <cstdio>
#include <exception>
#include <filesystem>
#include <new>

#include "pipeline/error.h"
#include "pipeline/manifest.h"
#include "pipeline/options.h"
#include "pipeline/progress.h"

namespace hepaflow {
namespace {

// Parses and runs, turning every failure into one line on stderr and an exit code.
int parse_and_run(CLI::App& app, int argc, char** argv, const std::string& program) {
  bool quiet = false;
  app.add_flag("--quiet", quiet, "no progress output");
  app.set_version_flag("--version",
                       std::string("hepaflow ") + hepaflow_version() + " (" + hepaflow_git_hash() + ")");
  app.parse_complete_callback([&quiet] { Progress::set_quiet(quiet); });
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : kExitUsageError;
  } catch (const OptionError& e) {
    // On a command line the options are flags, whatever their declaration calls them.
    std::fprintf(stderr, "%s: error: %s\n", program.c_str(), e.as_flags().what());
    return kExitInputError;
  } catch (const Error& e) {
    std::fprintf(stderr, "%s: error: %s\n", program.c_str(), e.what());
    return kExitInputError;
  } catch (const std::filesystem::filesystem_error& e) {
    // A path the file system cannot follow (a symlink loop, a name too long, no permission) is the
    // input's fault wherever it is met: the path and the system's reason.
    const Error error(e.path1(), "", e.code().message());
    std::fprintf(stderr, "%s: error: %s\n", program.c_str(), error.what());
    return kExitInputError;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "%s: error: out of memory\n", program.c_str());
    return kExitInputError;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: internal error (a bug in hepaflow; please report it): %s\n", program.c_str(),
                 e.what());
    return kExitInternalError;
  }
  return 0;
}

}  // namespace

int run_multi_command(int argc, char** argv, const std::vector<Command>& commands) {
  CLI::App app("hepaflow: from a liver CT scan to vessel networks, 1D blood flow and perfusion maps",
               "hepaflow");
  app.require_subcommand(1);
  app.fallthrough();
  std::string running = "hepaflow";
  for (const Command& command : commands) {
    CLI::App* sub = app.add_subcommand(command.name, command.summary);
    command.setup(*sub);
    sub->preparse_callback([&running, name = command.name](std::size_t) { running = "hepaflow " + name; });
  }
  return parse_and_run(app, argc, argv, running);
}

int run_single_command(int argc, char** argv, const std::vector<Command>& commands, const std::string& name) {
  for (const Command& command : commands) {
    if (command.name != name) continue;
    CLI::App app(command.summary, "hepaflow-" + name);
    command.setup(app);
    return parse_and_run(app, argc, argv, "hepaflow-" + name);
  }
  std::fprintf(stderr, "hepaflow-%s: internal error: no such command\n", name.c_str());
  return kExitInternalError;
}

}  // namespace hepaflow
