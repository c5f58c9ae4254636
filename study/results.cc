#include "spinner/study/results.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>
#include <system_error>
#include <utility>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "spinner/study/config_node.h"

namespace spinner::study {
namespace {

using Json = nlohmann::ordered_json;

// The parts of a dotted key; an empty part (a malformed key) is a program error.
std::vector<std::string> SplitPath(std::string_view path) {
  std::vector<std::string> parts = internal::SplitPath(path);
  if (parts.empty()) throw std::logic_error("malformed results key '" + std::string(path) + "'");
  return parts;
}

// The value at `path`, or nullptr.
const Json* Find(const Json& root, std::string_view path) {
  const Json* node = &root;
  for (const std::string& part : SplitPath(path)) {
    if (!node->is_object()) return nullptr;
    const auto it = node->find(part);
    if (it == node->end()) return nullptr;
    node = &*it;
  }
  return node;
}

void RequireFinite(std::string_view key, double value) {
  if (std::isfinite(value)) return;
  const char* what = std::isnan(value) ? "NaN" : (value > 0 ? "+inf" : "-inf");
  throw std::invalid_argument("results key '" + std::string(key) + "' is " + what +
                              "; results.json cannot hold NaN or infinity");
}

}  // namespace

Results::Results() : json_(std::make_unique<Json>(Json::object())) {}
Results::Results(const Results& other) : json_(std::make_unique<Json>(*other.json_)) {}
Results& Results::operator=(const Results& other) {
  json_ = std::make_unique<Json>(*other.json_);
  return *this;
}
Results::Results(Results&&) noexcept = default;
Results& Results::operator=(Results&&) noexcept = default;
Results::~Results() = default;

Json& Results::Slot(std::string_view path) { return Slot(SplitPath(path), path); }

Json& Results::Slot(const std::vector<std::string>& parts, std::string_view path) {
  if (parts.empty() || std::any_of(parts.begin(), parts.end(),
                                   [](const std::string& p) { return p.empty(); })) {
    throw std::logic_error("malformed results key '" + std::string(path) + "'");
  }
  if (parts.front() == "study" || parts.front() == "seed") {
    throw std::logic_error("results key '" + parts.front() + "' is reserved (given to Write)");
  }
  Json* node = json_.get();
  std::string walked;
  for (const std::string& part : parts) {
    if (!node->is_object() && !node->is_null()) {  // null: a new key, becomes an object
      throw std::logic_error("results key '" + std::string(path) + "': '" + walked +
                             "' already holds a " + node->type_name() + ", not an object");
    }
    walked += (walked.empty() ? "" : ".") + part;
    Json& child = (*node)[part];  // null if new
    node = &child;
  }
  return *node;
}

void Results::Put(std::string_view path, Json value) {
  Json& slot = Slot(path);
  if (slot.is_object() && !slot.empty() && !value.is_object()) {
    throw std::logic_error("results key '" + std::string(path) +
                           "' already holds an object; cannot replace it with a value");
  }
  slot = std::move(value);
}

void Results::Set(std::string_view path, double value) {
  RequireFinite(path, value);
  Put(path, value);
}
void Results::Set(std::string_view path, bool value) { Put(path, value); }
void Results::Set(std::string_view path, std::string_view value) { Put(path, std::string(value)); }
void Results::SetInteger(std::string_view path, std::int64_t value) { Put(path, value); }
void Results::SetUnsigned(std::string_view path, std::uint64_t value) { Put(path, value); }

void Results::Set(std::string_view path, const std::vector<double>& values) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    RequireFinite(std::string(path) + "[" + std::to_string(i) + "]", values[i]);
  }
  Put(path, Json(values));
}

void Results::Set(std::string_view path, const std::vector<std::string>& values) {
  Put(path, Json(values));
}

void Results::Set(std::string_view path, const Results& object) { Put(path, *object.json_); }

void Results::SetNull(std::string_view path) { Put(path, nullptr); }

void Results::Set(std::string_view path, const std::optional<double>& value) {
  if (value) {
    Set(path, *value);
  } else {
    SetNull(path);
  }
}

void Results::Set(std::string_view path, const std::optional<bool>& value) {
  if (value) {
    Set(path, *value);
  } else {
    SetNull(path);
  }
}

void Results::SetAt(const std::vector<std::string>& keys, double value) {
  std::string shown;
  for (const std::string& k : keys) shown += (shown.empty() ? "" : ".") + k;
  RequireFinite(shown, value);
  Json& slot = Slot(keys, shown);
  if (slot.is_object() && !slot.empty()) {
    throw std::logic_error("results key '" + shown + "' already holds an object");
  }
  slot = value;
}

void Results::Append(std::string_view path, double value) {
  if (!std::isfinite(value)) {
    const Json* existing = Find(*json_, path);
    const std::size_t index = existing != nullptr && existing->is_array() ? existing->size() : 0;
    RequireFinite(std::string(path) + "[" + std::to_string(index) + "]", value);
  }
  AppendJson(path, value);
}

void Results::Append(std::string_view path, const Results& object) {
  AppendJson(path, *object.json_);
}

void Results::AppendJson(std::string_view path, Json value) {
  Json& slot = Slot(path);
  if (!slot.is_null() && !slot.is_array()) {
    throw std::logic_error("results key '" + std::string(path) + "' holds a " +
                           slot.type_name() + ", not an array");
  }
  slot.push_back(std::move(value));
}

void Results::AddFigure(const FigureSpec& figure) {
  const std::filesystem::path file(figure.file);
  if (figure.file.empty() || file.extension() != ".png" || file.has_parent_path()) {
    throw std::invalid_argument("figure file '" + figure.file +
                                "' must be a plain file name ending in .png");
  }
  if (figure.kind != "line" && figure.kind != "xy" && figure.kind != "map" && figure.kind != "violin" &&
      figure.kind != "scatter" && figure.kind != "cdf") {
    throw std::invalid_argument("figure '" + figure.file + "': unknown kind '" + figure.kind +
                                "' (expected line, xy, map, violin, scatter or cdf)");
  }
  const bool line = figure.kind == "line" || figure.kind == "scatter";
  if (figure.csv.empty() || (line && figure.x.empty()) || figure.y.empty()) {
    throw std::invalid_argument("figure '" + figure.file + "' needs a csv" +
                                (line ? ", an x" : "") + " and y columns");
  }
  if ((figure.kind == "xy" || figure.kind == "map") && figure.y.size() % 2 != 0) {
    throw std::invalid_argument("figure '" + figure.file +
                                "': kind '" + figure.kind + "' needs y columns in pairs [x1, y1, x2, y2, ...]; "
                                "got " + std::to_string(figure.y.size()) + " columns");
  }
  Json entry = {{"file", figure.file}, {"kind", figure.kind}, {"csv", figure.csv}};
  if (!figure.x.empty()) entry["x"] = figure.x;
  entry["y"] = figure.y;
  if (!figure.title.empty()) entry["title"] = figure.title;
  if (!figure.xlabel.empty()) entry["xlabel"] = figure.xlabel;
  if (!figure.ylabel.empty()) entry["ylabel"] = figure.ylabel;
  entry["logx"] = figure.logx;
  entry["logy"] = figure.logy;
  AppendJson("figures", std::move(entry));
}

bool Results::Has(std::string_view path) const { return Find(*json_, path) != nullptr; }

std::string Results::Dump(std::string_view study, std::uint64_t seed) const {
  Json document = Json::object();
  document["study"] = std::string(study);
  document["seed"] = seed;
  for (const auto& [key, value] : json_->items()) document[key] = value;
  return document.dump(2) + "\n";
}

std::filesystem::path Results::Write(const std::filesystem::path& dir, std::string_view study,
                                     std::uint64_t seed) const {
  const std::string text = Dump(study, seed);
  const std::filesystem::path file = dir / "results.json";
  const std::filesystem::path temporary =
      dir / (".results.json.tmp." + std::to_string(static_cast<long>(::getpid())));
  std::error_code ec;
  if (!dir.empty()) std::filesystem::create_directories(dir, ec);
  if (ec) {
    throw std::runtime_error("cannot create directory '" + dir.string() + "': " + ec.message());
  }
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    out << text;
    out.close();
    if (!out) {
      std::filesystem::remove(temporary, ec);
      throw std::runtime_error("cannot write '" + temporary.string() + "'");
    }
  }
  std::filesystem::rename(temporary, file, ec);
  if (ec) {
    const std::string reason = ec.message();
    std::filesystem::remove(temporary, ec);
    throw std::runtime_error("cannot write '" + file.string() + "': " + reason);
  }
  return file;
}

}  // namespace spinner::study
