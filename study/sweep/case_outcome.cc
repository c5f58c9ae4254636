#include "spinner/study/sweep/case_outcome.h"

#include <cstring>
#include <fstream>
#include <sstream>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "spinner/study/sweep/sweep_spec.h"

namespace spinner::study::sweep {

using nlohmann::json;

std::string CaseOutcome::Status() const {
  if (signal != 0) {
    const char* name = ::strsignal(signal);
    return "signal " + std::to_string(signal) + (name ? std::string(" (") + name + ")" : "");
  }
  if (exit_status != 0) return "exit " + std::to_string(exit_status);
  if (!results) return "no results.json";
  return "ok";
}

std::string CaseOutcome::ToJson() const {
  const json j{{"index", index},   {"id", id},         {"args", args},     {"exit_status", exit_status},
               {"signal", signal}, {"ok", ok()},       {"status", Status()}, {"results", results},
               {"wall_s", wall_s}, {"host", host},     {"rank", rank},     {"stderr_tail", stderr_tail}};
  return j.dump(2);
}

CaseOutcome CaseOutcome::FromJson(const std::string& text, const std::string& source) {
  try {
    const json j = json::parse(text);
    CaseOutcome o;
    o.index = j.at("index").get<int>();
    o.id = j.at("id").get<std::string>();
    o.args = j.at("args").get<std::vector<std::string>>();
    o.exit_status = j.at("exit_status").get<int>();
    o.signal = j.at("signal").get<int>();
    o.results = j.at("results").get<bool>();
    o.wall_s = j.at("wall_s").get<double>();
    o.host = j.at("host").get<std::string>();
    o.rank = j.at("rank").get<int>();
    o.stderr_tail = j.at("stderr_tail").get<std::string>();
    return o;
  } catch (const json::exception& e) {
    throw SweepError(source + ": not a case record: " + e.what());
  }
}

void WriteCaseRecord(const std::filesystem::path& dir, const CaseOutcome& outcome) {
  const std::filesystem::path file = dir / "case.json", tmp = dir / "case.json.tmp";
  {
    std::ofstream out(tmp);
    out << outcome.ToJson() << "\n";
    if (!out) throw SweepError("cannot write " + tmp.string());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) throw SweepError("cannot write " + file.string() + ": " + ec.message());
}

std::optional<CaseOutcome> ReadCaseRecord(const std::filesystem::path& dir) {
  const std::filesystem::path file = dir / "case.json";
  std::ifstream in(file);
  if (!in) return std::nullopt;
  std::stringstream text;
  text << in.rdbuf();
  return CaseOutcome::FromJson(text.str(), file.string());
}

std::string TailOfFile(const std::filesystem::path& file, int max_lines, std::size_t max_bytes) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return {};
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  const std::streamoff start = size > static_cast<std::streamoff>(max_bytes) ? size - static_cast<std::streamoff>(max_bytes) : 0;
  in.seekg(start);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // Progress bars redraw with '\r': keep what a terminal would show of each line.
  std::string clean;
  for (char c : text) {
    if (c == '\r') {
      const std::size_t nl = clean.rfind('\n');
      clean.erase(nl == std::string::npos ? 0 : nl + 1);
    } else {
      clean += c;
    }
  }
  while (!clean.empty() && clean.back() == '\n') clean.pop_back();
  std::size_t at = clean.size();
  for (int lines = 0; lines < max_lines && at != std::string::npos && at > 0; ++lines) {
    at = clean.rfind('\n', at - 1);
  }
  return at == std::string::npos || at == 0 ? clean : clean.substr(at + 1);
}

namespace {

std::optional<double> NumberAt(const json& root, const std::string& path) {
  const json* node = &root;
  std::stringstream ss(path);
  std::string part;
  while (std::getline(ss, part, '.')) {
    if (node->is_object()) {
      const auto it = node->find(part);
      if (it == node->end()) return std::nullopt;
      node = &*it;
    } else if (node->is_array()) {
      char* end = nullptr;
      const unsigned long i = std::strtoul(part.c_str(), &end, 10);
      if (part.empty() || *end != '\0' || i >= node->size()) return std::nullopt;
      node = &(*node)[i];
    } else {
      return std::nullopt;
    }
  }
  if (node->is_boolean()) return node->get<bool>() ? 1.0 : 0.0;
  if (node->is_number()) return node->get<double>();
  return std::nullopt;
}

}  // namespace

std::vector<std::optional<double>> ReadJsonNumbers(const std::filesystem::path& file,
                                                   const std::vector<std::string>& paths) {
  std::vector<std::optional<double>> out(paths.size());
  std::ifstream in(file);
  if (!in) return out;
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {
    throw SweepError(file.string() + ": not JSON: " + e.what());
  }
  for (std::size_t i = 0; i < paths.size(); ++i) out[i] = NumberAt(j, paths[i]);
  return out;
}

std::optional<double> ReadJsonNumber(const std::filesystem::path& file, const std::string& path) {
  return ReadJsonNumbers(file, {path}).front();
}

std::string HostName() {
  char name[256] = {};
  if (::gethostname(name, sizeof(name) - 1) != 0) return "unknown";
  return name;
}

}  // namespace spinner::study::sweep
