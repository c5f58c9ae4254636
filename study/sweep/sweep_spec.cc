#include "spinner/study/sweep/sweep_spec.h"

#include <algorithm>
#include <charconv>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "spinner/study/suggest.h"

namespace spinner::study::sweep {
namespace {

constexpr double kPi = 3.14159265358979323846;

// --- counter-based random numbers: a draw's values depend on (seed, draw, key) only ----------
std::uint64_t Mix(std::uint64_t x) {  // splitmix64's finalizer
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

std::uint64_t HashName(const std::string& s) {  // FNV-1a: stable across platforms and runs
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : s) h = (h ^ c) * 0x100000001b3ull;
  return h;
}

class Stream {
 public:
  Stream(std::uint64_t seed, int draw, const std::string& key)
      : state_(Mix(Mix(Mix(seed) ^ static_cast<std::uint64_t>(draw)) ^ HashName(key))) {}
  double Uniform() {  // in (0, 1)
    state_ = Mix(state_ + 1);
    return (static_cast<double>(state_ >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  }
  double Gaussian() {  // Box-Muller
    const double u1 = Uniform(), u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
  }

 private:
  std::uint64_t state_;
};

// --- YAML helpers ----------------------------------------------------------------------------
std::string Where(const std::string& source, const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.line >= 0 ? source + ":" + std::to_string(mark.line + 1) : source;
}

[[noreturn]] void Fail(const std::string& source, const YAML::Node& node, const std::string& key,
                       const std::string& why) {
  throw SweepError(Where(source, node) + ": " + key + ": " + why);
}

std::string ScalarText(const std::string& source, const YAML::Node& node, const std::string& key) {
  if (!node.IsScalar()) Fail(source, node, key, "expects a value, got a " + std::string(node.IsMap() ? "map" : "list"));
  return node.Scalar();
}

// A YAML value as --set text: a scalar's text, or a flow list of scalars.
std::string ValueText(const std::string& source, const YAML::Node& node, const std::string& key) {
  if (node.IsScalar()) return node.Scalar();
  if (node.IsSequence()) {
    std::string text = "[";
    for (std::size_t i = 0; i < node.size(); ++i) {
      if (i) text += ", ";
      text += ScalarText(source, node[i], key + "[" + std::to_string(i) + "]");
    }
    return text + "]";
  }
  Fail(source, node, key, "expects a value or a list of values, got a map");
}

double Number(const std::string& source, const YAML::Node& node, const std::string& key) {
  const std::string text = ScalarText(source, node, key);
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(v)) {
    Fail(source, node, key, "expects a finite number, got '" + text + "'");
  }
  return v;
}

std::int64_t Integer(const std::string& source, const YAML::Node& node, const std::string& key, std::int64_t lo,
                     std::int64_t hi) {
  const double v = Number(source, node, key);
  if (v != std::floor(v) || v < static_cast<double>(lo) || v > static_cast<double>(hi)) {
    Fail(source, node, key, "expects an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got '" +
                                node.Scalar() + "'");
  }
  return static_cast<std::int64_t>(v);
}

bool Bool(const std::string& source, const YAML::Node& node, const std::string& key) {
  const std::string t = ScalarText(source, node, key);
  if (t == "true" || t == "True" || t == "TRUE") return true;
  if (t == "false" || t == "False" || t == "FALSE") return false;
  Fail(source, node, key, "expects true or false, got '" + t + "'");
}

void CheckKeys(const std::string& source, const YAML::Node& map, const std::string& prefix,
               const std::vector<std::string>& known) {
  for (const auto& kv : map) {
    const std::string k = kv.first.Scalar();
    if (std::find(known.begin(), known.end(), k) != known.end()) continue;
    const std::string close = ClosestMatch(k, known);
    Fail(source, kv.first, prefix + k,
         "unknown key" + (close.empty() ? "" : "; did you mean '" + prefix + close + "'?"));
  }
}

void RequireMap(const std::string& source, const YAML::Node& node, const std::string& key) {
  if (!node.IsMap()) Fail(source, node, key, "expects a map");
}

// A config key as a sweep may name it: dotted identifiers.
void CheckConfigKey(const std::string& source, const YAML::Node& node, const std::string& key) {
  bool ok = !key.empty() && key.front() != '.' && key.back() != '.' && key.find("..") == std::string::npos;
  for (char c : key) ok = ok && (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-');
  if (!ok) Fail(source, node, key, "is not a config key (dotted names of letters, digits, '_' and '-')");
}

Distribution ParseDistribution(const std::string& source, const YAML::Node& node, const std::string& key) {
  RequireMap(source, node, key);
  static const std::vector<std::string> kinds{"uniform", "normal", "log_uniform", "choice", "ball"};
  Distribution d;
  int given = 0;
  for (const auto& kv : node) {
    const std::string k = kv.first.Scalar();
    if (k == "size") {
      d.size = static_cast<int>(Integer(source, kv.second, key + ".size", 1, 1000));
      continue;
    }
    const auto it = std::find(kinds.begin(), kinds.end(), k);
    if (it == kinds.end()) {
      const std::string close = ClosestMatch(k, kinds);
      Fail(source, kv.first, key,
           "unknown distribution '" + k + "'" + (close.empty() ? "" : "; did you mean '" + close + "'?") +
               " (uniform, normal, log_uniform, choice, ball; and size)");
    }
    ++given;
    d.kind = static_cast<Distribution::Kind>(it - kinds.begin());
    const YAML::Node& v = kv.second;
    if (d.kind == Distribution::Kind::kChoice) {
      if (!v.IsSequence() || v.size() == 0) Fail(source, v, key, "choice expects a non-empty list");
      for (std::size_t i = 0; i < v.size(); ++i) d.choices.push_back(ValueText(source, v[i], key));
    } else if (d.kind == Distribution::Kind::kBall) {
      d.a = Number(source, v, key + ".ball");
      if (!(d.a > 0)) Fail(source, v, key, "ball expects a radius > 0");
    } else {
      if (!v.IsSequence() || v.size() != 2) Fail(source, v, key, k + " expects two numbers [" +
                                                                     (k == "normal" ? "mean, sigma" : "lo, hi") + "]");
      d.a = Number(source, v[0], key);
      d.b = Number(source, v[1], key);
      if (d.kind == Distribution::Kind::kNormal && !(d.b >= 0)) Fail(source, v, key, "normal's sigma must be >= 0");
      if (d.kind != Distribution::Kind::kNormal && !(d.a <= d.b)) Fail(source, v, key, k + " needs lo <= hi");
      if (d.kind == Distribution::Kind::kLogUniform && !(d.a > 0)) Fail(source, v, key, "log_uniform needs lo > 0");
    }
  }
  if (given != 1) Fail(source, node, key, "needs exactly one distribution (uniform, normal, log_uniform, choice, ball)");
  if (d.kind == Distribution::Kind::kBall && d.size == 0) Fail(source, node, key, "ball needs size (its dimension)");
  return d;
}

Parameter MakeParameter(std::string key, std::string text) {
  Parameter p{std::move(key), std::move(text), {}, false};
  std::string body = p.text;
  if (body.size() >= 2 && body.front() == '[' && body.back() == ']') body = body.substr(1, body.size() - 2);
  std::stringstream ss(body);
  std::string item;
  bool ok = true;
  while (std::getline(ss, item, ',')) {
    item.erase(0, item.find_first_not_of(" \t"));
    item.erase(item.find_last_not_of(" \t") + 1);
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (item.empty() || end != item.c_str() + item.size() || !std::isfinite(v)) {
      ok = false;
      break;
    }
    p.numbers.push_back(v);
  }
  p.numeric = ok && !p.numbers.empty();
  if (!p.numeric) p.numbers.clear();
  return p;
}

std::string DrawText(const Distribution& d, Stream* s) {
  const auto one = [&]() -> std::string {
    switch (d.kind) {
      case Distribution::Kind::kUniform: return FormatNumber(d.a + (d.b - d.a) * s->Uniform());
      case Distribution::Kind::kNormal: return FormatNumber(d.a + d.b * s->Gaussian());
      case Distribution::Kind::kLogUniform:
        return FormatNumber(std::exp(std::log(d.a) + (std::log(d.b) - std::log(d.a)) * s->Uniform()));
      case Distribution::Kind::kChoice: {
        const auto n = d.choices.size();
        return d.choices[std::min(n - 1, static_cast<std::size_t>(s->Uniform() * static_cast<double>(n)))];
      }
      case Distribution::Kind::kBall: break;
    }
    return {};
  };
  if (d.kind == Distribution::Kind::kBall) {  // direction from a Gaussian, radius r U^(1/n)
    std::vector<double> x(static_cast<std::size_t>(d.size));
    double norm = 0;
    for (double& v : x) {
      v = s->Gaussian();
      norm += v * v;
    }
    norm = std::sqrt(norm);
    const double r = d.a * std::pow(s->Uniform(), 1.0 / d.size);
    std::string text = "[";
    for (std::size_t i = 0; i < x.size(); ++i) text += (i ? ", " : "") + FormatNumber(r * x[i] / norm);
    return text + "]";
  }
  if (d.size == 0) return one();
  std::string text = "[";
  for (int i = 0; i < d.size; ++i) text += (i ? ", " : "") + one();
  return text + "]";
}

}  // namespace

std::string FormatNumber(double x) {
  char buffer[40];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), x);  // shortest round trip
  return std::string(buffer, result.ptr);
}

SweepSpec SweepSpec::Load(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw SweepError(file.string() + ": cannot read the sweep file");
  std::stringstream text;
  text << in.rdbuf();
  SweepSpec spec = Parse(text.str(), file.string());
  spec.file = file;
  return spec;
}

SweepSpec SweepSpec::Parse(std::string_view yaml, std::string_view source_view) {
  const std::string source(source_view);
  YAML::Node root;
  try {
    root = YAML::Load(std::string(yaml));
  } catch (const YAML::Exception& e) {
    throw SweepError(source + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg);
  }
  if (!root.IsMap()) throw SweepError(source + ": a sweep file is a map (study, set, grid, draws, seeds, figures)");
  CheckKeys(source, root, "", {"study", "args", "set", "grid", "draws", "seeds", "repeat", "quiet", "figures"});
  SweepSpec spec;
  if (!root["study"]) throw SweepError(source + ": study: missing (the study executable, e.g. spinner-track)");
  spec.study = ScalarText(source, root["study"], "study");
  if (spec.study.empty()) Fail(source, root["study"], "study", "is empty");

  if (const YAML::Node args = root["args"]) {
    if (!args.IsSequence()) Fail(source, args, "args", "expects a list of arguments");
    for (std::size_t i = 0; i < args.size(); ++i) spec.args.push_back(ScalarText(source, args[i], "args"));
  }
  std::set<std::string> keys;  // each config key once across set, grid and draws
  const auto claim = [&](const YAML::Node& node, const std::string& key) {
    CheckConfigKey(source, node, key);
    if (!keys.insert(key).second) Fail(source, node, key, "is given twice (in set, grid or draws)");
  };
  if (const YAML::Node set = root["set"]) {
    RequireMap(source, set, "set");
    for (const auto& kv : set) {
      const std::string key = kv.first.Scalar();
      claim(kv.first, key);
      spec.set.emplace_back(key, ValueText(source, kv.second, "set." + key));
    }
  }
  if (const YAML::Node grid = root["grid"]) {
    RequireMap(source, grid, "grid");
    for (const auto& kv : grid) {
      const std::string key = kv.first.Scalar();
      claim(kv.first, key);
      if (!kv.second.IsSequence() || kv.second.size() == 0) {
        Fail(source, kv.second, "grid." + key, "expects a non-empty list of values");
      }
      std::vector<std::string> values;
      for (std::size_t i = 0; i < kv.second.size(); ++i) {
        values.push_back(ValueText(source, kv.second[i], "grid." + key));
      }
      spec.grid.emplace_back(key, std::move(values));
    }
  }
  if (const YAML::Node draws = root["draws"]) {
    RequireMap(source, draws, "draws");
    CheckKeys(source, draws, "draws.", {"count", "seed", "keys"});
    if (!draws["count"] || !draws["keys"]) Fail(source, draws, "draws", "needs count and keys");
    spec.draws = static_cast<int>(Integer(source, draws["count"], "draws.count", 1, 1000000));
    if (draws["seed"]) {
      spec.draw_seed = static_cast<std::uint64_t>(Integer(source, draws["seed"], "draws.seed", 0, 1ll << 53));
    }
    RequireMap(source, draws["keys"], "draws.keys");
    for (const auto& kv : draws["keys"]) {
      const std::string key = kv.first.Scalar();
      claim(kv.first, key);
      spec.random.emplace_back(key, ParseDistribution(source, kv.second, "draws.keys." + key));
    }
    if (spec.random.empty()) Fail(source, draws["keys"], "draws.keys", "is empty");
  }
  if (const YAML::Node seeds = root["seeds"]) {
    spec.seeds.clear();
    if (seeds.IsSequence()) {
      for (std::size_t i = 0; i < seeds.size(); ++i) {
        spec.seeds.push_back(static_cast<std::uint64_t>(Integer(source, seeds[i], "seeds", 0, 1ll << 53)));
      }
    } else if (seeds.IsMap()) {
      CheckKeys(source, seeds, "seeds.", {"from", "count", "per_draw"});
      if (seeds["per_draw"]) spec.seed_per_draw = Bool(source, seeds["per_draw"], "seeds.per_draw");
      if (!seeds["from"] || (!seeds["count"] && !spec.seed_per_draw)) {
        Fail(source, seeds, "seeds", "a range needs from and count (or from and per_draw: true)");
      }
      if (spec.seed_per_draw && seeds["count"]) Fail(source, seeds, "seeds", "per_draw takes from, not count");
      if (spec.seed_per_draw && !root["draws"]) Fail(source, seeds, "seeds.per_draw", "needs draws");
      const auto from = Integer(source, seeds["from"], "seeds.from", 0, 1ll << 53);
      const auto count = spec.seed_per_draw ? 1 : Integer(source, seeds["count"], "seeds.count", 1, 1000000);
      for (std::int64_t i = 0; i < count; ++i) spec.seeds.push_back(static_cast<std::uint64_t>(from + i));
    } else {
      Fail(source, seeds, "seeds", "expects a list of seeds or {from, count}");
    }
    if (spec.seeds.empty()) Fail(source, seeds, "seeds", "is empty");
  }
  if (root["repeat"]) spec.repeat = static_cast<int>(Integer(source, root["repeat"], "repeat", 1, 10000));
  if (root["quiet"]) spec.quiet = Bool(source, root["quiet"], "quiet");
  if (const YAML::Node figures = root["figures"]) {
    RequireMap(source, figures, "figures");
    for (const auto& kv : figures) {
      FigureSpec f;
      f.name = kv.first.Scalar();
      const std::string key = "figures." + f.name;
      if (kv.second.IsMap()) {
        CheckKeys(source, kv.second, key + ".", {"path", "worst"});
        if (!kv.second["path"]) Fail(source, kv.second, key, "needs path");
        f.path = ScalarText(source, kv.second["path"], key + ".path");
        if (kv.second["worst"]) {
          const std::string w = ScalarText(source, kv.second["worst"], key + ".worst");
          if (w != "max" && w != "min") Fail(source, kv.second["worst"], key + ".worst", "expects max or min");
          f.worst_is_max = w == "max";
        }
      } else {
        f.path = ScalarText(source, kv.second, key);
      }
      if (f.path.empty()) Fail(source, kv.second, key, "path is empty");
      for (const FigureSpec& g : spec.figures) {
        if (g.name == f.name) Fail(source, kv.first, key, "is given twice");
      }
      spec.figures.push_back(std::move(f));
    }
  }
  if (spec.figures.empty()) {
    throw SweepError(source + ": figures: missing (name the results.json values to gather)");
  }
  if (spec.num_cases() > 1000000) throw SweepError(source + ": more than 1,000,000 cases");
  return spec;
}

int SweepSpec::num_cells() const {
  long long n = 1;
  for (const auto& g : grid) n = std::min<long long>(n * static_cast<long long>(g.second.size()), 10000000);
  return static_cast<int>(n);
}

int SweepSpec::num_cases() const {
  const long long n = static_cast<long long>(num_cells()) * std::max(draws, 1) *
                      static_cast<long long>(seeds.size()) * repeat;
  return static_cast<int>(std::min<long long>(n, 1000000000));
}

std::vector<SweepCase> ExpandCases(const SweepSpec& spec) {
  const int cells = spec.num_cells(), draws = std::max(spec.draws, 1);
  const int seeds = static_cast<int>(spec.seeds.size()), total = spec.num_cases();
  const int width = std::max<int>(4, static_cast<int>(std::to_string(std::max(total - 1, 0)).size()));
  std::vector<SweepCase> cases;
  cases.reserve(static_cast<std::size_t>(total));
  for (int cell = 0; cell < cells; ++cell) {
    std::vector<Parameter> grid;
    int rest = cell;  // the last grid key varies fastest
    std::vector<int> digits(spec.grid.size());
    for (int k = static_cast<int>(spec.grid.size()) - 1; k >= 0; --k) {
      const int n = static_cast<int>(spec.grid[static_cast<std::size_t>(k)].second.size());
      digits[static_cast<std::size_t>(k)] = rest % n;
      rest /= n;
    }
    for (std::size_t k = 0; k < spec.grid.size(); ++k) {
      grid.push_back(MakeParameter(spec.grid[k].first, spec.grid[k].second[static_cast<std::size_t>(digits[k])]));
    }
    for (int d = 0; d < draws; ++d) {
      std::vector<Parameter> drawn;
      for (const auto& [key, dist] : spec.random) {
        Stream stream(spec.draw_seed, d, key);
        drawn.push_back(MakeParameter(key, DrawText(dist, &stream)));
      }
      for (int s = 0; s < seeds; ++s) {
        for (int r = 0; r < spec.repeat; ++r) {
          SweepCase c;
          c.index = static_cast<int>(cases.size());
          c.id = std::to_string(c.index);
          c.id.insert(0, static_cast<std::size_t>(std::max(0, width - static_cast<int>(c.id.size()))), '0');
          c.cell = cell;
          c.draw = spec.draws > 0 ? d : -1;
          c.seed = spec.seed_per_draw ? spec.seeds.front() + static_cast<std::uint64_t>(d)
                                      : spec.seeds[static_cast<std::size_t>(s)];
          c.repeat = r;
          c.grid = grid;
          c.drawn = drawn;
          cases.push_back(std::move(c));
        }
      }
    }
  }
  return cases;
}

std::vector<std::string> SweepCase::Arguments(const SweepSpec& spec, const std::filesystem::path& out_dir) const {
  std::vector<std::string> a;
  if (spec.quiet) a.push_back("--quiet");
  a.insert(a.end(), {"--out", out_dir.string(), "--seed", std::to_string(seed)});
  a.insert(a.end(), spec.args.begin(), spec.args.end());
  for (const auto& [key, text] : spec.set) a.insert(a.end(), {"--set", key + "=" + text});
  for (const Parameter& p : grid) a.insert(a.end(), {"--set", p.key + "=" + p.text});
  for (const Parameter& p : drawn) a.insert(a.end(), {"--set", p.key + "=" + p.text});
  return a;
}

const Parameter* SweepCase::Find(const std::string& key) const {
  for (const Parameter& p : grid) {
    if (p.key == key) return &p;
  }
  for (const Parameter& p : drawn) {
    if (p.key == key) return &p;
  }
  return nullptr;
}

std::string CellLabel(const SweepSpec& spec, const SweepCase& c) {
  if (spec.grid.empty()) return "all";
  std::string label;
  for (const Parameter& p : c.grid) label += (label.empty() ? "" : ", ") + p.key + "=" + p.text;
  return label;
}

std::string ExpandFigurePath(const std::string& path, const SweepCase& c, const SweepSpec& spec) {
  std::string out;
  std::size_t i = 0;
  while (i < path.size()) {
    const std::size_t open = path.find('{', i);
    if (open == std::string::npos) {
      out += path.substr(i);
      break;
    }
    const std::size_t close = path.find('}', open);
    if (close == std::string::npos) throw SweepError("figure path '" + path + "': '{' without '}'");
    out += path.substr(i, open - i);
    const std::string key = path.substr(open + 1, close - open - 1);
    const Parameter* p = c.Find(key);
    std::string value;
    if (p != nullptr) {
      value = p->text;
    } else {
      const auto it = std::find_if(spec.set.begin(), spec.set.end(), [&](const auto& kv) { return kv.first == key; });
      if (it == spec.set.end()) {
        throw SweepError("figure path '" + path + "': {" + key + "} is not a key of the sweep (set, grid or draws)");
      }
      value = it->second;
    }
    out += value;
    i = close + 1;
  }
  return out;
}

}  // namespace spinner::study::sweep
