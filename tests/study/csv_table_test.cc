#include "spinner/study/csv_table.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "tests/test_utilities/temp_dir.h"

namespace spinner::study {
namespace {

using testing::ReadFile;
using testing::TempDir;

TEST(CsvTableTest, ShorterColumnsArePaddedAndConstantsRepeat) {
  const TempDir dir;
  CsvTable table;
  table.Add("t", {0.0, 0.5, 1.0});
  table.Add("x_m", {1.5, 2.0});
  table.AddConstant("threshold_m", 0.05);
  EXPECT_EQ(table.rows(), 3u);
  table.Write(dir.path() / "a.csv");
  EXPECT_EQ(ReadFile(dir.path() / "a.csv"), "t,x_m,threshold_m\n0,1.5,0.05\n0.5,2,0.05\n1,nan,0.05\n");
}

TEST(CsvTableTest, ANameGivenTwiceIsRejected) {
  CsvTable table;
  table.Add("t", {0.0});
  EXPECT_THROW(table.Add("t", {1.0}), std::invalid_argument);
  EXPECT_THROW(table.AddConstant("t", 1.0), std::invalid_argument);
}

}  // namespace
}  // namespace spinner::study
