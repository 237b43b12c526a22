#include "pipeline/progress.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <utility>

namespace hepaflow {
namespace {

std::atomic<bool> g_quiet{false};
std::atomic<bool> g_plain{false};

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

Progress::Progress(std::string label, std::size_t n_steps)
    : label_(std::move(label)),
      n_steps_(std::max<std::size_t>(n_steps, 1)),
      terminal_(!g_plain && ::isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()) {}

Progress::~Progress() { finish(); }

void Progress::set_quiet(bool quiet) { g_quiet = quiet; }

void Progress::set_plain(bool plain) { g_plain = plain; }

void Progress::note(const std::string& line) {
  if (g_quiet) return;
  std::fprintf(stderr, "%s\n", line.c_str());
}

void Progress::advance(std::size_t n_done) {
  n_done_ = std::min(n_steps_, n_done_ + n_done);
  draw();
}

void Progress::draw() {
  if (g_quiet || finished_) return;
  const double fraction = static_cast<double>(n_done_) / static_cast<double>(n_steps_);
  if (terminal_) {
    const int percent = static_cast<int>(fraction * 100.0);
    if (percent == last_percent_) return;
    last_percent_ = percent;
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(fraction * kWidth);
    std::fprintf(stderr, "\r%s [%-*.*s] %3d%% %.1f s", label_.c_str(), kWidth, filled,
                 "##############################", percent, seconds_since(start_));
    std::fflush(stderr);
  } else {
    const int decile = static_cast<int>(fraction * 10.0);
    if (decile == last_decile_ || decile == 10) return;
    last_decile_ = decile;
    std::fprintf(stderr, "%s: %d%% (%.1f s)\n", label_.c_str(), decile * 10, seconds_since(start_));
  }
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  if (g_quiet) return;
  if (terminal_) {
    std::fprintf(stderr, "\r%s [##############################] 100%% %.1f s\n", label_.c_str(),
                 seconds_since(start_));
  } else {
    std::fprintf(stderr, "%s: done (%.1f s)\n", label_.c_str(), seconds_since(start_));
  }
}

}  // namespace hepaflow
