// Atomic output: every file hepaflow writes goes to a temporary name beside its destination and is
// renamed into place only after the writer finished, so a failure (an exception, a crash, a full
// disk) never leaves a half-written file under the real name.
#pragma once

#include <filesystem>
#include <functional>
#include <ostream>
#include <string_view>

namespace hepaflow {

// Calls `write(temporary_path)`, which must create that file (with any library: ITK, VTK, OpenCV...),
// then renames it to `destination`. The parent folder is created if needed. On an exception the
// temporary file is removed and the exception propagates. The temporary name keeps the destination's
// extensions ("x.tmp-1234.nii.gz"), since several writers pick the format from the extension.
void write_atomically(const std::filesystem::path& destination,
                      const std::function<void(const std::filesystem::path& temporary)>& write);

// The same for text and binary streams written by hepaflow itself.
void write_stream_atomically(const std::filesystem::path& destination,
                             const std::function<void(std::ostream& out)>& write, bool binary = false);

// Convenience for small text files.
void write_text_atomically(const std::filesystem::path& destination, std::string_view text);

// A command's output folder, replaced whole. The command writes into a staging folder beside it
// (`<folder>.partial-<pid>`) and commit() swaps that into place, so a rerun leaves no file of an earlier
// run (the vessels of a network that shrank) and a killed run leaves the previous results whole.
// Staging and swapped-out folders of processes that no longer run are cleaned up (or, when the folder
// itself is missing, put back) when the next one starts. A folder that exists, holds files and has
// no manifest.json was not written by hepaflow: it is refused rather than replaced.
class OutputFolder {
 public:
  explicit OutputFolder(std::filesystem::path destination);
  ~OutputFolder();  // removes the staging folder unless committed
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;

  // Where the command writes.
  const std::filesystem::path& path() const { return staging_; }
  const std::filesystem::path& destination() const { return destination_; }
  // Puts the staging folder in the destination's place.
  void commit();

 private:
  std::filesystem::path destination_;
  std::filesystem::path staging_;
  bool committed_ = false;
};

// Reads a whole file as it is (binary or text), or throws Error naming it.
std::string read_file_bytes(const std::filesystem::path& file);
// Reads a whole text file, or throws Error naming it (also when it holds a NUL byte: no text does).
std::string read_text_file(const std::filesystem::path& file);

}  // namespace hepaflow
