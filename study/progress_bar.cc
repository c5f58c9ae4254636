#include "spinner/study/progress_bar.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include <unistd.h>

namespace spinner::study {
namespace {

constexpr double kQuietSeconds = 2.0;     // draw nothing for runs shorter than this
constexpr double kRedrawSeconds = 0.1;    // at most 10 redraws a second
constexpr double kCheckSeconds = 0.01;    // aim to read the clock this often
constexpr std::uint32_t kMaxStride = 1u << 20;
constexpr int kBarWidth = 20;

double Seconds(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

}  // namespace

std::string FormatDuration(double seconds) {
  char buffer[32];
  if (seconds < 60.0) {
    std::snprintf(buffer, sizeof(buffer), "%.1f s", seconds);
  } else if (seconds < 3600.0) {
    const int s = static_cast<int>(seconds);
    std::snprintf(buffer, sizeof(buffer), "%dm%02ds", s / 60, s % 60);
  } else {
    const int s = static_cast<int>(std::min(seconds, 1e8));
    std::snprintf(buffer, sizeof(buffer), "%dh%02dm", s / 3600, (s / 60) % 60);
  }
  return buffer;
}

ProgressBar::ProgressBar(std::string label, double t_end, bool enabled)
    : label_(std::move(label)),
      t_end_(t_end),
      active_(enabled && ::isatty(STDERR_FILENO) == 1),
      start_(Clock::now()),
      last_check_(start_),
      last_draw_(start_) {}

ProgressBar::~ProgressBar() { Finish(); }

void ProgressBar::Tick(double t) {
  const Clock::time_point now = Clock::now();
  const double since_check = Seconds(now - last_check_);
  last_check_ = now;
  if (since_check < 0.5 * kCheckSeconds) {
    stride_ = std::min(kMaxStride, stride_ * 2);
  } else if (since_check > 2.0 * kCheckSeconds && stride_ > 1) {
    stride_ /= 2;
  }
  const double wall = Seconds(now - start_);
  if (wall < kQuietSeconds || Seconds(now - last_draw_) < kRedrawSeconds) return;
  last_draw_ = now;
  Draw(t, wall);
}

void ProgressBar::Draw(double t, double wall_s) {
  const std::string line = Format(t, wall_s);
  std::fprintf(stderr, "\r%s\033[K", line.c_str());  // \033[K: clear the rest of the line
  std::fflush(stderr);
  drawn_ = true;
}

std::string ProgressBar::Format(double t, double wall_s) const {
  const double fraction =
      t_end_ > 0.0 && std::isfinite(t) ? std::clamp(t / t_end_, 0.0, 1.0) : 0.0;
  const int filled = static_cast<int>(fraction * kBarWidth + 1e-9);
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.append(static_cast<std::size_t>(kBarWidth - filled), '.');
  char numbers[96];
  std::snprintf(numbers, sizeof(numbers), "%5.1f%%  t %.2f/%.2f s", 100.0 * fraction, t, t_end_);
  std::string line = label_ + " [" + bar + "] " + numbers + "  wall " + FormatDuration(wall_s);
  if (fraction > 0.0 && fraction < 1.0) {
    line += "  ETA " + FormatDuration(wall_s * (1.0 - fraction) / fraction);
  }
  return line;
}

void ProgressBar::Finish() {
  if (!drawn_) return;
  Draw(last_t_, Seconds(Clock::now() - start_));
  std::fputc('\n', stderr);
  std::fflush(stderr);
  drawn_ = false;
  active_ = false;
}

}  // namespace spinner::study
