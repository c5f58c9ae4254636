#include "spinner/study/csv_writer.h"

#include <gtest/gtest.h>

#include <limits>

#include "tests/test_utilities/temp_dir.h"

namespace spinner::study {
namespace {

using testing::ReadFile;
using testing::TempDir;

TEST(CsvWriterTest, WritesHeaderAndShortestRoundTripNumbers) {
  const TempDir dir;
  const auto file = dir.path() / "a.csv";
  {
    CsvWriter csv(file, {"t", "x_m", "flag"});
    csv.AddRow({0.0, 0.1, 1.0});
    csv.AddRow(std::vector<double>{0.30000000000000004, -1e-300,
                                   std::numeric_limits<double>::quiet_NaN()});
    csv.AddRow({1.0, std::numeric_limits<double>::infinity(),
                -std::numeric_limits<double>::infinity()});
    EXPECT_EQ(csv.rows(), 3u);
    EXPECT_EQ(csv.columns(), 3u);
  }  // the destructor closes
  EXPECT_EQ(ReadFile(file), "t,x_m,flag\n0,0.1,1\n0.30000000000000004,-1e-300,nan\n1,inf,-inf\n");
}

TEST(CsvWriterTest, Errors) {
  const TempDir dir;
  EXPECT_THROW(CsvWriter(dir.path() / "a.csv", {}), std::invalid_argument);
  EXPECT_THROW(CsvWriter(dir.path() / "a.csv", {"t", "a,b"}), std::invalid_argument);
  EXPECT_THROW(CsvWriter(dir.path() / "no" / "such" / "a.csv", {"t"}), std::runtime_error);
  CsvWriter csv(dir.path() / "b.csv", {"t", "y"});
  try {
    csv.AddRow({1.0});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("row 0 has 1 values, the header has 2"),
              std::string::npos)
        << e.what();
  }
  csv.Close();
  EXPECT_THROW(csv.AddRow({1.0, 2.0}), std::logic_error);
  csv.Close();  // twice is fine
}

}  // namespace
}  // namespace spinner::examples
