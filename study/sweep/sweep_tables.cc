#include "spinner/study/sweep/sweep_tables.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <numeric>
#include <optional>

#include <nlohmann/json.hpp>

#include "spinner/study/csv_writer.h"
#include "spinner/study/statistics.h"

namespace spinner::study::sweep {
namespace {

using nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A swept key as table columns: a scalar number, a vector (components and norm), or text.
struct KeyColumns {
  std::string key;
  bool drawn = false;
  int size = 0;  // 0: scalar (number or text); n: a vector of n numbers
};

std::vector<double> Ranks(const std::vector<double>& v) {
  std::vector<std::size_t> order(v.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return v[a] < v[b]; });
  std::vector<double> rank(v.size());
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i;
    while (j + 1 < order.size() && v[order[j + 1]] == v[order[i]]) ++j;
    const double r = 0.5 * static_cast<double>(i + j);
    for (std::size_t k = i; k <= j; ++k) rank[order[k]] = r;
    i = j + 1;
  }
  return rank;
}

std::string Quote(const std::string& s) {
  if (!s.empty() && s.find_first_of(" \t\"'\\$`*?[]{}()<>|&;!#~") == std::string::npos) return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string Safe(const std::string& s) {
  std::string out;
  for (char c : s) out += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return out;
}

json Number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

}  // namespace

double SpearmanCorrelation(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() != y.size() || x.size() < 3) return kNaN;
  const std::vector<double> rx = Ranks(x), ry = Ranks(y);
  const double n = static_cast<double>(x.size());
  const double mx = std::accumulate(rx.begin(), rx.end(), 0.0) / n, my = std::accumulate(ry.begin(), ry.end(), 0.0) / n;
  double sxy = 0, sxx = 0, syy = 0;
  for (std::size_t i = 0; i < rx.size(); ++i) {
    sxy += (rx[i] - mx) * (ry[i] - my);
    sxx += (rx[i] - mx) * (rx[i] - mx);
    syy += (ry[i] - my) * (ry[i] - my);
  }
  return sxx > 0 && syy > 0 ? sxy / std::sqrt(sxx * syy) : kNaN;
}

SweepTotals WriteSweepTables(const SweepSpec& spec, const std::vector<SweepCase>& cases,
                             const std::filesystem::path& out_dir, const std::string& executable,
                             const SweepRunStats* stats) {
  SweepTotals totals;
  totals.cases = static_cast<int>(cases.size());
  const std::size_t nf = spec.figures.size();

  // --- what each case gave --------------------------------------------------------------------
  struct Row {
    std::optional<CaseOutcome> outcome;
    std::vector<double> figures;  // NaN: no value
  };
  std::vector<Row> rows(cases.size());
  double case_wall_total = 0;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const std::filesystem::path dir = out_dir / "cases" / cases[i].id;
    rows[i].outcome = ReadCaseRecord(dir);
    rows[i].figures.assign(nf, kNaN);
    if (!rows[i].outcome) {
      ++totals.not_run;
      continue;
    }
    ++totals.finished;
    case_wall_total += rows[i].outcome->wall_s;
    if (rows[i].outcome->ok()) {
      ++totals.ok;
    } else {
      ++totals.failed;
    }
    std::vector<std::string> paths;
    for (const FigureSpec& f : spec.figures) paths.push_back(ExpandFigurePath(f.path, cases[i], spec));
    const std::vector<std::optional<double>> values = ReadJsonNumbers(dir / "results.json", paths);
    for (std::size_t f = 0; f < nf; ++f) rows[i].figures[f] = values[f].value_or(kNaN);
  }

  // --- swept keys -------------------------------------------------------------------------------
  std::vector<KeyColumns> keys;
  const auto add_key = [&](const std::string& key, bool drawn) {
    KeyColumns k{key, drawn, 0};
    for (const SweepCase& c : cases) {
      const Parameter* p = c.Find(key);
      if (p != nullptr && p->numeric && (p->numbers.size() > 1 || p->text.front() == '[')) {
        k.size = std::max(k.size, static_cast<int>(p->numbers.size()));
      }
    }
    keys.push_back(k);
  };
  for (const auto& g : spec.grid) add_key(g.first, false);
  for (const auto& r : spec.random) add_key(r.first, true);
  const auto key_number = [](const Parameter* p, int component) {  // -1: the norm, or the scalar
    if (p == nullptr || !p->numeric) return kNaN;
    if (component >= 0) return component < static_cast<int>(p->numbers.size()) ? p->numbers[static_cast<std::size_t>(component)] : kNaN;
    if (p->numbers.size() == 1 && p->text.front() != '[') return p->numbers.front();
    double n = 0;
    for (double v : p->numbers) n += v * v;
    return std::sqrt(n);
  };
  const auto norm_name = [](const KeyColumns& k) { return k.size > 0 ? "|" + k.key + "|" : k.key; };

  // --- sweep.csv --------------------------------------------------------------------------------
  std::vector<std::string> header{"case", "cell", "draw", "seed", "repeat"};
  for (const KeyColumns& k : keys) {
    if (k.size > 0) {
      for (int i = 0; i < k.size; ++i) header.push_back(k.key + "[" + std::to_string(i) + "]");
    }
    header.push_back(norm_name(k));
  }
  header.insert(header.end(), {"status", "wall_s", "rank", "host"});
  for (const FigureSpec& f : spec.figures) header.push_back(f.name);
  header.insert(header.end(), {"dir", "command"});
  {
    CsvWriter csv(out_dir / "sweep.csv", header);
    for (std::size_t i = 0; i < cases.size(); ++i) {
      const SweepCase& c = cases[i];
      const std::filesystem::path dir = out_dir / "cases" / c.id;
      std::vector<std::string> cells{c.id, std::to_string(c.cell), c.draw >= 0 ? std::to_string(c.draw) : "",
                                     std::to_string(c.seed), std::to_string(c.repeat)};
      for (const KeyColumns& k : keys) {
        const Parameter* p = c.Find(k.key);
        if (k.size > 0) {
          for (int j = 0; j < k.size; ++j) {
            const double v = key_number(p, j);
            cells.push_back(std::isfinite(v) ? FormatNumber(v) : "");
          }
          const double v = key_number(p, -1);
          cells.push_back(std::isfinite(v) ? FormatNumber(v) : "");
        } else {
          cells.push_back(p != nullptr ? p->text : "");
        }
      }
      const std::optional<CaseOutcome>& o = rows[i].outcome;
      cells.push_back(o ? o->Status() : "not run");
      cells.push_back(o ? FormatNumber(o->wall_s) : "");
      cells.push_back(o ? std::to_string(o->rank) : "");
      cells.push_back(o ? o->host : "");
      for (double v : rows[i].figures) cells.push_back(std::isfinite(v) ? FormatNumber(v) : "");
      cells.push_back(std::filesystem::relative(dir, out_dir).string());
      std::string command = Quote(executable);
      for (const std::string& a : c.Arguments(spec, dir)) command += " " + Quote(a);
      cells.push_back(command);
      csv.AddTextRow(cells);
    }
    csv.Close();
  }

  // --- summary.json -----------------------------------------------------------------------------
  json cells = json::array();
  for (int cell = 0; cell < spec.num_cells(); ++cell) {
    std::vector<std::size_t> members;
    for (std::size_t i = 0; i < cases.size(); ++i) {
      if (cases[i].cell == cell) members.push_back(i);
    }
    if (members.empty()) continue;
    json jc{{"cell", cell}, {"label", CellLabel(spec, cases[members.front()])}};
    json values = json::object();
    for (const Parameter& p : cases[members.front()].grid) values[p.key] = p.text;
    jc["values"] = values;
    int finished = 0, ok = 0;
    json failed = json::array();
    for (std::size_t i : members) {
      const std::optional<CaseOutcome>& o = rows[i].outcome;
      if (!o) continue;
      ++finished;
      if (o->ok()) {
        ++ok;
      } else {
        failed.push_back({{"case", o->id}, {"status", o->Status()}, {"dir", "cases/" + o->id},
                          {"stderr_tail", o->stderr_tail}});
      }
    }
    jc["cases"] = members.size();
    jc["finished"] = finished;
    jc["ok"] = ok;
    jc["failed"] = failed;
    json figures = json::object(), sensitivity = json::object();
    for (std::size_t f = 0; f < nf; ++f) {
      const FigureSpec& fs = spec.figures[f];
      std::vector<double> v;
      std::vector<std::size_t> who;
      for (std::size_t i : members) {
        if (rows[i].outcome && std::isfinite(rows[i].figures[f])) {
          v.push_back(rows[i].figures[f]);
          who.push_back(i);
        }
      }
      json jf{{"count", v.size()}};
      if (!v.empty()) {
        const double mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
        const auto worst = fs.worst_is_max ? std::max_element(v.begin(), v.end()) : std::min_element(v.begin(), v.end());
        const SweepCase& wc = cases[who[static_cast<std::size_t>(worst - v.begin())]];
        jf["mean"] = Number(mean);
        jf["median"] = Number(Percentile(v, 0.5));
        jf["p05"] = Number(Percentile(v, 0.05));
        jf["p95"] = Number(Percentile(v, 0.95));
        jf["min"] = Number(*std::min_element(v.begin(), v.end()));
        jf["max"] = Number(*std::max_element(v.begin(), v.end()));
        jf["worst"] = {{"value", Number(*worst)}, {"case", wc.id}, {"dir", "cases/" + wc.id}};
      }
      figures[fs.name] = jf;
      // Which drawn keys go with this figure's worst cases.
      json js = json::object();
      for (const KeyColumns& k : keys) {
        if (!k.drawn) continue;
        std::vector<double> kv, fv;
        for (std::size_t n = 0; n < who.size(); ++n) {
          const double x = key_number(cases[who[n]].Find(k.key), -1);
          if (std::isfinite(x)) {
            kv.push_back(x);
            fv.push_back(v[n]);
          }
        }
        if (kv.size() < 3) continue;
        const std::vector<double> kr = Ranks(kv), fr = Ranks(fv);
        std::vector<std::size_t> order(kv.size());
        std::iota(order.begin(), order.end(), 0);
        std::sort(order.begin(), order.end(),
                  [&](std::size_t a, std::size_t b) { return fs.worst_is_max ? fr[a] > fr[b] : fr[a] < fr[b]; });
        const std::size_t tenth = std::max<std::size_t>(1, kv.size() / 10);
        double worst_rank = 0;
        for (std::size_t n = 0; n < tenth; ++n) worst_rank += kr[order[n]] / static_cast<double>(kv.size() - 1);
        js[norm_name(k)] = {{"spearman", Number(SpearmanCorrelation(kv, fv))},
                            {"worst_rank", Number(worst_rank / static_cast<double>(tenth))}};
      }
      if (!js.empty()) sensitivity[fs.name] = js;
    }
    jc["figures"] = figures;
    if (!sensitivity.empty()) jc["sensitivity"] = sensitivity;
    cells.push_back(jc);
  }
  json summary{{"study", spec.study},
               {"sweep_file", spec.file.string()},
               {"cases", totals.cases},
               {"finished", totals.finished},
               {"ok", totals.ok},
               {"failed", totals.failed},
               {"not_run", totals.not_run},
               {"case_wall_s_total", case_wall_total},
               {"cells", cells}};
  if (stats != nullptr) {
    summary["run"] = {{"wall_s", stats->wall_s}, {"ran", stats->ran}, {"skipped", stats->skipped},
                      {"interrupted", stats->interrupted}};
  }
  const auto write = [&](const std::string& name, const json& j) {
    const std::filesystem::path file = out_dir / name, tmp = out_dir / (name + ".tmp");
    {
      std::ofstream out(tmp);
      out << j.dump(2) << "\n";
      if (!out) throw SweepError("cannot write " + tmp.string());
    }
    std::error_code ec;
    std::filesystem::rename(tmp, file, ec);
    if (ec) throw SweepError("cannot write " + file.string() + ": " + ec.message());
  };
  write("summary.json", summary);

  // --- results.json: the sweep's record and its figures -----------------------------------------
  json plots = json::array();
  for (const FigureSpec& f : spec.figures) {
    plots.push_back({{"file", "cdf_" + Safe(f.name) + ".png"}, {"csv", "sweep.csv"}, {"kind", "cdf"},
                     {"y", json::array({f.name})}, {"title", spec.study + ": " + f.name + " over " +
                                                                 std::to_string(totals.ok) + " cases (CDF)"},
                     {"xlabel", f.name}, {"ylabel", "fraction of cases"}});
    for (const KeyColumns& k : keys) {
      bool numeric = false;
      for (const SweepCase& c : cases) numeric = numeric || std::isfinite(key_number(c.Find(k.key), -1));
      if (!numeric) continue;
      plots.push_back({{"file", Safe(f.name) + "_vs_" + Safe(norm_name(k)) + ".png"}, {"csv", "sweep.csv"},
                       {"kind", "scatter"}, {"x", norm_name(k)}, {"y", json::array({f.name})},
                       {"title", spec.study + ": " + f.name + " against " + norm_name(k)},
                       {"xlabel", norm_name(k)}, {"ylabel", f.name}});
    }
  }
  json results{{"study", "sweep"},      {"swept_study", spec.study}, {"cases", totals.cases},
               {"finished", totals.finished}, {"ok", totals.ok},      {"failed", totals.failed},
               {"not_run", totals.not_run}, {"case_wall_s_total", case_wall_total}};
  if (stats != nullptr) results["wall_s"] = stats->wall_s;
  results["figures"] = plots;
  write("results.json", results);
  return totals;
}

}  // namespace spinner::study::sweep
