#include "spinner/study/progress_bar.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>

namespace spinner::study {
namespace {

TEST(ProgressBarTest, DisabledOrNotATerminalDrawsNothing) {
  ::testing::internal::CaptureStderr();
  {
    ProgressBar disabled("x", 10.0, false);
    EXPECT_FALSE(disabled.active());
    ProgressBar enabled("y", 10.0, true);
    EXPECT_EQ(enabled.active(), ::isatty(STDERR_FILENO) == 1);  // captured: not a terminal
    for (int i = 0; i < 100000; ++i) {
      disabled.Update(i * 1e-4);
      enabled.Update(i * 1e-4);
    }
    disabled.Finish();
  }
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

TEST(ProgressBarTest, FormatShowsPercentSimTimeWallAndEta) {
  const ProgressBar bar("gust", 20.0, false);
  EXPECT_EQ(bar.Format(10.0, 3.0),
            "gust [##########..........]  50.0%  t 10.00/20.00 s  wall 3.0 s  ETA 3.0 s");
  EXPECT_EQ(bar.Format(20.0, 125.0),
            "gust [####################] 100.0%  t 20.00/20.00 s  wall 2m05s");
  EXPECT_EQ(bar.Format(0.0, 0.5), "gust [....................]   0.0%  t 0.00/20.00 s  wall 0.5 s");
  EXPECT_EQ(bar.Format(5.0, 7200.0).substr(0, 60),
            "gust [#####...............]  25.0%  t 5.00/20.00 s  wall 2h0");
}

TEST(ProgressBarTest, DisabledUpdateIsCheap) {
  ProgressBar bar("x", 1.0, false);
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < 10'000'000; ++i) bar.Update(i * 1e-7);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LT(seconds / 1e7, 50e-9);  // a branch; 50 ns leaves room for a loaded machine
}

}  // namespace
}  // namespace spinner::examples
