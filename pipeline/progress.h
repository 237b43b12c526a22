// Progress of a long stage: a bar redrawn in place when stderr is a terminal, and a plain line every
// tenth of the way (and at the end) otherwise, so that logs of batch runs stay readable.
#pragma once

#include <chrono>
#include <cstddef>
#include <string>

namespace hepaflow {

class Progress {
 public:
  // `n_steps` is the total amount of work, in whatever unit the stage counts (time steps, slices).
  Progress(std::string label, std::size_t n_steps);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void advance(std::size_t n_done = 1);
  // Ends the line (a finished bar, or a closing "done" line); called by the destructor if needed.
  void finish();

  // Disables all progress output of this process (for tests and --quiet).
  static void set_quiet(bool quiet);
  // Plain lines instead of a bar redrawn in place, also on a terminal: for several stages running at
  // once (`hepaflow run -j N`), whose bars would overwrite each other.
  static void set_plain(bool plain);
  // One line of a stage's report or a warning on stderr (a line of its own, also when quiet is off
  // and a bar is being drawn); nothing when quiet.
  static void note(const std::string& line);

 private:
  void draw();

  std::string label_;
  std::size_t n_steps_;
  std::size_t n_done_ = 0;
  int last_decile_ = -1;
  int last_percent_ = -1;
  bool finished_ = false;
  bool terminal_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace hepaflow
