#pragma once

/// @file
/// ProgressBar: a one-line progress display for a simulation on stderr.
///
///   ProgressBar bar("lemniscate", t_end, !options.quiet());
///   while (t < t_end) { ...step...; bar.Update(t); }
///   bar.Finish();
///
/// draws, redrawn in place with `\r`:
///
///   lemniscate [##########..........]  50.0%  t 10.00/20.00 s  wall 3.1 s  ETA 3.1 s
///
/// Simulation time runs from 0 to `t_end`. The bar draws only if `enabled`, stderr is a
/// terminal, and the run has been going for more than 2 s of wall time (short runs stay
/// silent); it redraws at most 10 times a second. The ETA assumes wall time per simulated
/// second stays what it has been so far.
///
/// Update() is meant to be called every step: when the bar is disabled it is one branch; when
/// enabled it reads the steady clock only every `stride` calls, with `stride` adapted so the
/// clock is read roughly every 10 ms. Finish() (also run by the destructor) draws the final
/// state and ends the line, if anything was drawn.

#include <chrono>
#include <cstdint>
#include <string>

namespace spinner::study {

/// `12.3 s`, `4m05s`, `2h10m`: a duration as the bar shows it.
std::string FormatDuration(double seconds);

class ProgressBar {
 public:
  ProgressBar(std::string label, double t_end, bool enabled);
  ~ProgressBar();

  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  void Update(double t) {
    if (!active_) return;
    last_t_ = t;
    if (++calls_ < stride_) return;
    calls_ = 0;
    Tick(t);
  }

  void Finish();

  /// True if the bar will draw (enabled and stderr is a terminal).
  bool active() const { return active_; }

  /// The line drawn for sim time `t` after `wall_s` seconds (exposed for tests).
  std::string Format(double t, double wall_s) const;

 private:
  using Clock = std::chrono::steady_clock;

  void Tick(double t);
  void Draw(double t, double wall_s);

  std::string label_;
  double t_end_;
  bool active_;
  bool drawn_ = false;
  std::uint32_t calls_ = 0;
  std::uint32_t stride_ = 1;
  double last_t_ = 0.0;
  Clock::time_point start_;
  Clock::time_point last_check_;
  Clock::time_point last_draw_;
};

}  // namespace spinner::study
