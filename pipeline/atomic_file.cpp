#include "pipeline/atomic_file.h"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <fstream>
#include <sstream>
#include <system_error>

#include "pipeline/error.h"

namespace hepaflow {
namespace {

// "dir/name.nii.gz" -> "dir/name.tmp-<pid>-<n>.nii.gz": unique per process and call, and with the
// destination's full extension so that format-by-extension writers still pick the right format.
std::filesystem::path temporary_name(const std::filesystem::path& destination) {
  static std::atomic<unsigned> counter{0};
  const std::string filename = destination.filename().string();
  const auto first_dot = filename.find('.', 1);
  const std::string stem = filename.substr(0, first_dot);
  const std::string extensions = first_dot == std::string::npos ? "" : filename.substr(first_dot);
  return destination.parent_path() /
         (stem + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + extensions);
}

// "<folder>.<tag>-<pid>" beside `folder`.
std::filesystem::path sibling(const std::filesystem::path& folder, const std::string& tag, long pid) {
  return folder.parent_path() / (folder.filename().string() + "." + tag + "-" + std::to_string(pid));
}

// The pid of a sibling "<folder>.<tag>-<pid>", or -1 when `entry` is not one.
long sibling_pid(const std::filesystem::path& folder, const std::string& tag,
                 const std::filesystem::path& entry) {
  const std::string prefix = folder.filename().string() + "." + tag + "-";
  const std::string name = entry.filename().string();
  if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) return -1;
  const std::string digits = name.substr(prefix.size());
  if (digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 9) return -1;
  return std::stol(digits);
}

bool process_runs(long pid) {
  return pid == ::getpid() || ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
}

// What killed runs left beside `folder`: staging folders are removed; a swapped-out folder is put back
// when the swap did not finish (the folder itself is missing), else removed.
void clean_up_after_killed_runs(const std::filesystem::path& folder) {
  const std::filesystem::path parent = folder.parent_path().empty() ? "." : folder.parent_path();
  std::error_code ec;
  if (!std::filesystem::is_directory(parent, ec)) return;
  for (const auto& entry : std::filesystem::directory_iterator(parent, ec)) {
    for (const char* tag : {"partial", "old"}) {
      const long pid = sibling_pid(folder, tag, entry.path());
      if (pid < 0 || process_runs(pid)) continue;
      if (std::string(tag) == "old" && !std::filesystem::exists(folder)) {
        std::filesystem::rename(entry.path(), folder, ec);
      } else {
        std::filesystem::remove_all(entry.path(), ec);
      }
    }
  }
}

}  // namespace

OutputFolder::OutputFolder(std::filesystem::path destination) : destination_(std::move(destination)) {
  require(!destination_.empty() && destination_.filename() != "." && destination_.filename() != "..",
          destination_, "", "an output folder needs a name of its own");
  clean_up_after_killed_runs(destination_);
  std::error_code ec;
  if (std::filesystem::is_directory(destination_, ec) && !std::filesystem::is_empty(destination_, ec)) {
    require(std::filesystem::exists(destination_ / "manifest.json"), destination_, "",
            "exists, holds files and was not written by hepaflow (no manifest.json): it would be replaced "
            "whole; give a new or empty folder");
  }
  require(!std::filesystem::exists(destination_) || std::filesystem::is_directory(destination_), destination_,
          "", "exists and is not a folder");
  staging_ = sibling(destination_, "partial", ::getpid());
  std::filesystem::remove_all(staging_, ec);
  std::filesystem::create_directories(staging_, ec);
  if (ec) throw Error(staging_, "", "cannot create folder: " + ec.message());
}

OutputFolder::~OutputFolder() {
  if (committed_) return;
  std::error_code ec;
  std::filesystem::remove_all(staging_, ec);
}

void OutputFolder::commit() {
  std::error_code ec;
  const std::filesystem::path old = sibling(destination_, "old", ::getpid());
  const bool had_one = std::filesystem::exists(destination_);
  if (had_one) {
    std::filesystem::rename(destination_, old, ec);
    if (ec) throw Error(destination_, "", "cannot move the previous results aside: " + ec.message());
  }
  std::filesystem::rename(staging_, destination_, ec);
  if (ec) {
    std::error_code ignored;
    if (had_one) std::filesystem::rename(old, destination_, ignored);
    throw Error(destination_, "", "cannot move the new results into place: " + ec.message());
  }
  committed_ = true;
  if (had_one) std::filesystem::remove_all(old, ec);
}

void write_atomically(const std::filesystem::path& destination,
                      const std::function<void(const std::filesystem::path& temporary)>& write) {
  std::error_code ec;
  if (destination.has_parent_path()) {
    std::filesystem::create_directories(destination.parent_path(), ec);
    if (ec) throw Error(destination.parent_path(), "", "cannot create folder: " + ec.message());
  }
  const std::filesystem::path temporary = temporary_name(destination);
  try {
    write(temporary);
    if (!std::filesystem::exists(temporary)) {
      throw Error(destination, "", "the writer produced no file");
    }
    std::filesystem::rename(temporary, destination, ec);
    if (ec) throw Error(destination, "", "cannot move the finished file into place: " + ec.message());
  } catch (...) {
    std::filesystem::remove(temporary, ec);
    throw;
  }
}

void write_stream_atomically(const std::filesystem::path& destination,
                             const std::function<void(std::ostream& out)>& write, bool binary) {
  write_atomically(destination, [&](const std::filesystem::path& temporary) {
    std::ofstream out(temporary, binary ? std::ios::binary | std::ios::out : std::ios::out);
    if (!out) throw Error(destination, "", "cannot open for writing");
    write(out);
    out.flush();
    if (!out) throw Error(destination, "", "write failed (disk full?)");
  });
}

void write_text_atomically(const std::filesystem::path& destination, std::string_view text) {
  write_stream_atomically(destination, [&](std::ostream& out) { out << text; });
}

std::string read_file_bytes(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    throw Error(file, "", std::filesystem::exists(file) ? "cannot open for reading" : "no such file");
  }
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

std::string read_text_file(const std::filesystem::path& file) {
  std::string text = read_file_bytes(file);
  // No text format hepaflow reads holds a NUL byte; a file that does is binary or corrupt (a write cut
  // short on a crash leaves a run of them), and parsers that stop at the NUL would read on silently.
  if (const std::size_t nul = text.find('\0'); nul != std::string::npos) {
    const auto line = 1 + std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(nul), '\n');
    throw Error(file, "line " + std::to_string(line) + " (byte " + std::to_string(nul + 1) + ")",
                "holds a NUL byte: not a text file, or corrupt (a write cut short?)");
  }
  return text;
}

}  // namespace hepaflow
