// tools/plot_study.py on results.json figures written by Results::AddFigure: the "xy" and
// "violin" kinds draw PNGs; an odd "xy" column list and an unknown kind fail naming them.
// Skipped without SPINNER_SOURCE_DIR (set by ctest) or matplotlib for /usr/bin/python3.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "spinner/study/results.h"
#include "tests/test_utilities/temp_dir.h"

namespace spinner::examples {
namespace {

using testing::ReadFile;
using testing::TempDir;

// A reference path (4 rows) and a longer flown path (5 rows) sharing one CSV, and two trials'
// errors with a gap.
constexpr const char* kCsv =
    "t,ref_x_m,ref_y_m,flown_x_m,flown_y_m,trial_1_m,trial_2_m\n"
    "0,0,0,0.1,0,0.10,0.20\n"
    "1,1,1,1.1,0.9,0.15,0.25\n"
    "2,2,0,2.1,0.1,0.12,\n"
    "3,3,1,3.0,1.1,0.20,0.30\n"
    "4,,,4.1,0.1,0.11,0.22\n";

class PlotStudyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const char* source = std::getenv("SPINNER_SOURCE_DIR");
    if (source == nullptr ||
        std::system("/usr/bin/python3 -c 'import matplotlib' >/dev/null 2>&1") != 0) {
      GTEST_SKIP() << "no SPINNER_SOURCE_DIR or no matplotlib for /usr/bin/python3";
    }
    script_ = std::string(source) + "/tools/plot_study.py";
    dir_.Write("a.csv", kCsv);
  }

  // Runs plot_study.py on the directory; returns its exit status, stderr in `error`.
  int Plot(std::string* error = nullptr) {
    const std::filesystem::path err = dir_.path() / "stderr.txt";
    const std::string command = "/usr/bin/python3 '" + script_ + "' '" + dir_.path().string() +
                                "' >/dev/null 2>'" + err.string() + "'";
    const int status = std::system(command.c_str());
    if (error != nullptr) *error = ReadFile(err);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  TempDir dir_;
  std::string script_;
};

TEST_F(PlotStudyTest, XyAndViolinFiguresArePng) {
  study::Results r;
  study::FigureSpec paths;
  paths.file = "paths.png";
  paths.csv = "a.csv";
  paths.kind = "xy";
  paths.y = {"ref_x_m", "ref_y_m", "flown_x_m", "flown_y_m"};
  r.AddFigure(paths);
  study::FigureSpec errors;
  errors.file = "errors.png";
  errors.csv = "a.csv";
  errors.kind = "violin";
  errors.y = {"trial_1_m", "trial_2_m"};
  errors.title = "Tracking error per trial";
  r.AddFigure(errors);
  study::FigureSpec line;  // the default kind still works next to them
  line.file = "line.png";
  line.csv = "a.csv";
  line.y = {"trial_1_m"};
  r.AddFigure(line);
  r.Write(dir_.path(), "plot-test", 1);

  std::string error;
  ASSERT_EQ(Plot(&error), 0) << error;
  for (const char* name : {"paths.png", "errors.png", "line.png"}) {
    const std::string png = ReadFile(dir_.path() / name);
    ASSERT_GT(png.size(), 8u) << name;
    EXPECT_EQ(png.substr(1, 3), "PNG") << name;
  }
}

TEST_F(PlotStudyTest, EntryWithoutKindIsALineFigure) {
  dir_.Write("results.json",
             R"({"study": "s", "figures": [{"file": "old.png", "csv": "a.csv", "y": ["ref_x_m"]}]})");
  std::string error;
  ASSERT_EQ(Plot(&error), 0) << error;
  EXPECT_TRUE(std::filesystem::exists(dir_.path() / "old.png"));
}

// Results refuses these, so the entries are written by hand as another tool might.
TEST_F(PlotStudyTest, OddXyColumnsFailNamingTheFigure) {
  dir_.Write("results.json", R"({"study": "s", "figures": [{"file": "paths.png", "kind": "xy",
      "csv": "a.csv", "y": ["ref_x_m", "ref_y_m", "flown_x_m"]}]})");
  std::string error;
  EXPECT_EQ(Plot(&error), 1);
  EXPECT_NE(error.find("paths.png"), std::string::npos) << error;
  EXPECT_NE(error.find("kind 'xy' needs y columns in pairs"), std::string::npos) << error;
  EXPECT_NE(error.find("got 3 columns"), std::string::npos) << error;
  EXPECT_FALSE(std::filesystem::exists(dir_.path() / "paths.png"));
}

TEST_F(PlotStudyTest, UnknownKindFailsNamingIt) {
  dir_.Write("results.json", R"({"study": "s", "figures": [{"file": "s.png", "kind": "pie",
      "csv": "a.csv", "y": ["ref_x_m"]}]})");
  std::string error;
  EXPECT_EQ(Plot(&error), 1);
  EXPECT_NE(error.find("s.png"), std::string::npos) << error;
  EXPECT_NE(error.find("unknown kind 'pie'"), std::string::npos) << error;
}

// A sweep's table: text columns beside numbers, a figure against a key, and a CDF.
TEST_F(PlotStudyTest, ScatterAndCdfFiguresDrawFromATableWithTextColumns) {
  dir_.Write("sweep.csv", "case,mass,status,rms_m,command\n0000,0.9,ok,0.03,\"spinner-track --set a=1\"\n"
                          "0001,1.1,exit 3,,spinner-track\n0002,1.0,ok,0.02,spinner-track\n");
  dir_.Write("results.json", R"({"study": "sweep", "figures": [
      {"file": "rms_vs_mass.png", "kind": "scatter", "csv": "sweep.csv", "x": "mass", "y": ["rms_m"]},
      {"file": "cdf_rms.png", "kind": "cdf", "csv": "sweep.csv", "y": ["rms_m"]}]})");
  std::string error;
  ASSERT_EQ(Plot(&error), 0) << error;
  for (const char* name : {"rms_vs_mass.png", "cdf_rms.png"}) {
    EXPECT_EQ(ReadFile(dir_.path() / name).substr(1, 3), "PNG") << name;
  }
  // Drawing a text column is an error naming its first non-number.
  dir_.Write("results.json", R"({"study": "sweep", "figures": [
      {"file": "s.png", "kind": "scatter", "csv": "sweep.csv", "x": "mass", "y": ["status"]}]})");
  EXPECT_EQ(Plot(&error), 1);
  EXPECT_NE(error.find("sweep.csv:2: column 'status': 'ok' is not a number"), std::string::npos) << error;
}

TEST_F(PlotStudyTest, MissingColumnAndEmptyViolinNameTheColumn) {
  dir_.Write("results.json", R"({"study": "s", "figures": [{"file": "v.png", "kind": "violin",
      "csv": "a.csv", "y": ["trial_1_m", "trial_9_m"]}]})");
  std::string error;
  EXPECT_EQ(Plot(&error), 1);
  EXPECT_NE(error.find("figure v.png: no column 'trial_9_m' in a.csv"), std::string::npos)
      << error;
  dir_.Write("gap.csv", "t,e_m\n0,\n1,nan\n");
  dir_.Write("results.json", R"({"study": "s", "figures": [{"file": "v.png", "kind": "violin",
      "csv": "gap.csv", "y": ["e_m"]}]})");
  EXPECT_EQ(Plot(&error), 1);
  EXPECT_NE(error.find("figure v.png: column 'e_m' in gap.csv has no values"), std::string::npos)
      << error;
}

}  // namespace
}  // namespace spinner::examples
