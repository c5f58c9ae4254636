#include "spinner/study/results.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <optional>
#include <nlohmann/json.hpp>

#include "tests/test_utilities/temp_dir.h"

namespace spinner::study {
namespace {

using testing::ReadFile;
using testing::TempDir;

template <typename F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(ResultsTest, WriteRoundTripsThroughNlohmann) {
  Results r;
  r.Set("hover.yaw_rate_rad_s", 9.3);
  r.Set("hover.plate_mm", 30);
  r.Set("trials", std::size_t{3});
  r.Set("converged", true);
  r.Set("integrator", "cvode-bdf");
  r.Set("name", std::string("lemniscate"));
  r.Set("rms_m", std::vector<double>{0.15, 0.16, 0.13});
  r.Set("labels", std::vector<std::string>{"a", "b"});
  r.Append("errors", 1.5);
  r.Append("errors", 2.5);
  Results trial;
  trial.Set("rms_m", 0.15);
  r.Append("per_trial", trial);
  r.Set("nested", trial);
  r.Set("hover.yaw_rate_rad_s", 9.4);  // replaces

  const TempDir dir;
  const auto file = r.Write(dir.path() / "run", "anti-torque", 42);
  EXPECT_EQ(file, dir.path() / "run" / "results.json");
  const std::string text = ReadFile(file);
  const auto j = nlohmann::json::parse(text);
  EXPECT_EQ(j["study"], "anti-torque");
  EXPECT_EQ(j["seed"], 42u);
  EXPECT_DOUBLE_EQ(j["hover"]["yaw_rate_rad_s"].get<double>(), 9.4);
  EXPECT_EQ(j["hover"]["plate_mm"], 30);
  EXPECT_EQ(j["trials"], 3);
  EXPECT_EQ(j["converged"], true);
  EXPECT_EQ(j["integrator"], "cvode-bdf");
  EXPECT_EQ(j["name"], "lemniscate");
  EXPECT_EQ(j["rms_m"], (std::vector<double>{0.15, 0.16, 0.13}));
  EXPECT_EQ(j["labels"], (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(j["errors"], (std::vector<double>{1.5, 2.5}));
  EXPECT_DOUBLE_EQ(j["per_trial"][0]["rms_m"].get<double>(), 0.15);
  EXPECT_DOUBLE_EQ(j["nested"]["rms_m"].get<double>(), 0.15);
  // study and seed first, then insertion order; pretty printed; no temporary left behind.
  EXPECT_EQ(text.rfind("{\n  \"study\": \"anti-torque\",\n  \"seed\": 42,\n  \"hover\": {", 0), 0u)
      << text;
  EXPECT_EQ(text.back(), '\n');
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path() / "run"),
                          std::filesystem::directory_iterator()),
            1);
  // Writing again replaces the file.
  r.Set("trials", 4);
  r.Write(dir.path() / "run", "anti-torque", 42);
  EXPECT_EQ(nlohmann::json::parse(ReadFile(file))["trials"], 4);
}

TEST(ResultsTest, RefusesNonFiniteNamingTheKey) {
  Results r;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(ErrorOf([&] { r.Set("gust.max_m", nan); }),
            "results key 'gust.max_m' is NaN; results.json cannot hold NaN or infinity");
  EXPECT_EQ(ErrorOf([&] { r.Set("x", -inf); }),
            "results key 'x' is -inf; results.json cannot hold NaN or infinity");
  EXPECT_EQ(ErrorOf([&] { r.Set("v", std::vector<double>{1.0, inf}); }),
            "results key 'v[1]' is +inf; results.json cannot hold NaN or infinity");
  r.Append("a", 1.0);
  EXPECT_EQ(ErrorOf([&] { r.Append("a", nan); }),
            "results key 'a[1]' is NaN; results.json cannot hold NaN or infinity");
  EXPECT_THROW(r.Set("y", nan), std::invalid_argument);
  // Nothing was stored by the failed calls.
  EXPECT_FALSE(r.Has("gust"));
  EXPECT_FALSE(r.Has("x"));
  EXPECT_FALSE(r.Has("v"));
  EXPECT_EQ(r.json()["a"].size(), 1u);
}

TEST(ResultsTest, PathConflictsAreLogicErrors) {
  Results r;
  r.Set("a", 1.0);
  EXPECT_EQ(ErrorOf([&] { r.Set("a.b", 2.0); }),
            "results key 'a.b': 'a' already holds a number, not an object");
  r.Set("o.x", 1.0);
  EXPECT_EQ(ErrorOf([&] { r.Set("o", 2.0); }),
            "results key 'o' already holds an object; cannot replace it with a value");
  EXPECT_EQ(ErrorOf([&] { r.Append("a", 2.0); }), "results key 'a' holds a number, not an array");
  EXPECT_EQ(ErrorOf([&] { r.Set("a..b", 1.0); }), "malformed results key 'a..b'");
  EXPECT_EQ(ErrorOf([&] { r.Set("seed", 1); }), "results key 'seed' is reserved (given to Write)");
  EXPECT_EQ(ErrorOf([&] { r.Set("study.x", 1); }),
            "results key 'study' is reserved (given to Write)");
  EXPECT_THROW(r.Set("", 1.0), std::logic_error);
  EXPECT_TRUE(r.Has("o.x"));
  EXPECT_FALSE(r.Has("o.y"));
}

TEST(ResultsTest, Figures) {
  Results r;
  FigureSpec f;
  f.file = "error.png";
  f.csv = "error.csv";
  f.x = "tolerance";
  f.y = {"error_m"};
  f.logx = true;
  f.logy = true;
  r.AddFigure(f);
  f.file = "b.png";
  f.title = "B";
  r.AddFigure(f);
  const auto& figures = r.json()["figures"];
  ASSERT_EQ(figures.size(), 2u);
  EXPECT_EQ(figures[0]["file"], "error.png");
  EXPECT_EQ(figures[0]["y"][0], "error_m");
  EXPECT_EQ(figures[0]["logx"], true);
  EXPECT_FALSE(figures[0].contains("title"));
  EXPECT_EQ(figures[1]["title"], "B");
  f.file = "sub/x.png";
  EXPECT_THROW(r.AddFigure(f), std::invalid_argument);
  f.file = "x.svg";
  EXPECT_THROW(r.AddFigure(f), std::invalid_argument);
  f.file = "x.png";
  f.y.clear();
  EXPECT_THROW(r.AddFigure(f), std::invalid_argument);
  EXPECT_EQ(figures.size(), 2u);  // the failed calls added nothing
}

TEST(ResultsTest, FigureKinds) {
  Results r;
  FigureSpec line;
  line.file = "line.png";
  line.csv = "a.csv";
  line.y = {"v"};
  r.AddFigure(line);
  FigureSpec xy;
  xy.file = "paths.png";
  xy.csv = "paths.csv";
  xy.kind = "xy";
  xy.x.clear();  // ignored by "xy", so it may be empty
  xy.y = {"ref_x_m", "ref_y_m", "flown_x_m", "flown_y_m"};
  r.AddFigure(xy);
  FigureSpec violin;
  violin.file = "errors.png";
  violin.csv = "errors.csv";
  violin.kind = "violin";
  violin.y = {"trial_1_m", "trial_2_m", "trial_3_m"};  // any number of columns
  r.AddFigure(violin);
  const auto& figures = r.json()["figures"];
  ASSERT_EQ(figures.size(), 3u);
  EXPECT_EQ(figures[0]["kind"], "line");
  EXPECT_EQ(figures[0]["x"], "t");
  EXPECT_EQ(figures[1]["kind"], "xy");
  EXPECT_FALSE(figures[1].contains("x"));
  EXPECT_EQ(figures[1]["y"].size(), 4u);
  EXPECT_EQ(figures[2]["kind"], "violin");
  EXPECT_EQ(figures[2]["y"][2], "trial_3_m");

  xy.file = "odd.png";
  xy.y = {"ref_x_m", "ref_y_m", "flown_x_m"};
  EXPECT_EQ(ErrorOf([&] { r.AddFigure(xy); }),
            "figure 'odd.png': kind 'xy' needs y columns in pairs [x1, y1, x2, y2, ...]; "
            "got 3 columns");
  FigureSpec map = xy;  // a map: the first pair is the point cloud, in pairs like xy
  map.file = "map.png";
  map.kind = "map";
  EXPECT_EQ(ErrorOf([&] { r.AddFigure(map); }),
            "figure 'map.png': kind 'map' needs y columns in pairs [x1, y1, x2, y2, ...]; got 3 columns");
  line.file = "pie.png";
  line.kind = "pie";
  EXPECT_EQ(ErrorOf([&] { r.AddFigure(line); }),
            "figure 'pie.png': unknown kind 'pie' (expected line, xy, map, violin, scatter or cdf)");
  EXPECT_THROW(r.AddFigure(line), std::invalid_argument);
  line.kind = "line";
  line.x.clear();  // a line figure still needs its x column
  EXPECT_EQ(ErrorOf([&] { r.AddFigure(line); }),
            "figure 'pie.png' needs a csv, an x and y columns");
  EXPECT_EQ(figures.size(), 3u);
}

TEST(ResultsTest, CopiesAreIndependentAndWriteErrorsNameTheFile) {
  Results a;
  a.Set("x", 1.0);
  Results b = a;
  b.Set("x", 2.0);
  EXPECT_EQ(a.json()["x"], 1.0);
  a = b;
  EXPECT_EQ(a.json()["x"], 2.0);
  Results moved = std::move(b);
  b = a;  // a moved-from Results can be assigned again
  EXPECT_EQ(b.json()["x"], 2.0);
  a.Append("self", a);  // appending itself copies first
  EXPECT_EQ(a.json()["self"][0]["x"], 2.0);

  const TempDir dir;
  dir.Write("plain_file", "x");
  const std::string error = ErrorOf([&] { a.Write(dir.path() / "plain_file", "s", 1); });
  EXPECT_NE(error.find("plain_file"), std::string::npos) << error;
}

TEST(ResultsTest, NullForAFigureThatDoesNotApplyAndLiteralKeys) {
  Results r;
  r.SetNull("drift_pct");
  r.Set("ate_m", std::optional<double>());
  r.Set("goal", std::optional<bool>(true));
  EXPECT_TRUE(r.json().at("ate_m").is_null());
  EXPECT_TRUE(r.json().at("goal").get<bool>());
  r.SetAt({"sphere_coverage", "spinning_9.3", "0.1"}, 0.25);
  r.SetAt({"sphere_coverage", "spinning_9.3", "1"}, 0.5);
  EXPECT_TRUE(r.json().at("drift_pct").is_null());
  EXPECT_DOUBLE_EQ(r.json().at("sphere_coverage").at("spinning_9.3").at("0.1").get<double>(), 0.25);
  EXPECT_EQ(r.json().at("sphere_coverage").at("spinning_9.3").size(), 2u);
  EXPECT_THROW(r.SetAt({"x", ""}, 1.0), std::logic_error);
  EXPECT_THROW(r.SetAt({"x"}, NAN), std::invalid_argument);
  EXPECT_THROW(r.SetAt({"sphere_coverage"}, 1.0), std::logic_error);
}

}  // namespace
}  // namespace spinner::examples
