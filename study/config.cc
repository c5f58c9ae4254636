#include "spinner/study/config.h"

#include <yaml-cpp/yaml.h>

#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <system_error>
#include <utility>

#include "spinner/study/config_node.h"
#include "spinner/study/suggest.h"

namespace spinner::study {
namespace {

using Node = internal::ConfigNode;
using Type = Node::Type;
using internal::ClassifyScalar;
using internal::CollectPaths;
using internal::Join;
using internal::Scalar;
using internal::SplitPath;
using internal::TypeName;

// ---- reading YAML --------------------------------------------------------------------------

Scalar Classify(const YAML::Node& node) {
  if (node.IsNull()) return Scalar{Scalar::Kind::kNull};
  const std::string& tag = node.Tag();
  return ClassifyScalar(node.Scalar(), tag == "!" || tag == "tag:yaml.org,2002:str");
}

// "string 'abc'", "number 2.5", "a sequence", ... for "got ..." in messages.
std::string Describe(const YAML::Node& node) {
  if (node.IsNull()) return "no value";
  if (node.IsSequence()) return "a sequence";
  if (node.IsMap()) return "a map";
  const std::string& s = node.Scalar();
  switch (Classify(node).kind) {
    case Scalar::Kind::kNull: return "null '" + s + "'";
    case Scalar::Kind::kBool: return "bool " + s;
    case Scalar::Kind::kInteger: return "integer " + s;
    case Scalar::Kind::kNumber: return "number " + s;
    case Scalar::Kind::kNonFinite: return "'" + s + "'";
    case Scalar::Kind::kString: return "string '" + s + "'";
  }
  return "?";
}

// ---- suggestions ---------------------------------------------------------------------------

std::string_view LastComponent(std::string_view path) {
  const std::size_t dot = path.rfind('.');
  return dot == std::string_view::npos ? path : path.substr(dot + 1);
}

// "; did you mean 'plant.mass'?" or "".
std::string Suggestion(std::string_view wrong, const Node& root, const std::string& prefix) {
  std::vector<std::string> known;
  CollectPaths(root, prefix, &known);
  std::string best = ClosestMatch(wrong, known);
  if (best.empty()) {  // the right name at the wrong depth: 'mass' for 'plant.mass'
    for (const std::string& path : known) {
      if (LastComponent(path) != LastComponent(wrong)) continue;
      if (!best.empty()) return "";  // ambiguous
      best = path;
    }
  }
  return best.empty() ? "" : "; did you mean '" + best + "'?";
}

// ---- building the defaults -----------------------------------------------------------------

[[noreturn]] void DefaultsError(const YAML::Mark& mark, const std::string& message) {
  throw std::logic_error("Config defaults:" + std::to_string(mark.line + 1) + ": " + message);
}

Node BuildDefault(const YAML::Node& value, const std::string& path, const YAML::Mark& key_mark) {
  Node node;
  if (value.IsMap()) {
    node.type = Type::kMap;
    for (auto it = value.begin(); it != value.end(); ++it) {
      const YAML::Node key = it->first;  // a copy: the iterator yields temporaries
      if (!key.IsScalar() || key.Scalar().empty() || key.Scalar().find('.') != std::string::npos) {
        DefaultsError(key.Mark(), "keys must be non-empty strings without '.' (under '" + path +
                                      "')");
      }
      const std::string child_path = Join(path, key.Scalar());
      if (node.Child(key.Scalar()) != nullptr) {
        DefaultsError(key.Mark(), "duplicate key '" + child_path + "'");
      }
      node.keys.push_back(key.Scalar());
      node.children.push_back(BuildDefault(it->second, child_path, key.Mark()));
    }
    return node;
  }
  if (value.IsSequence()) {
    node.type = Type::kNumbers;
    for (const YAML::Node& element : value) {
      const Scalar s = element.IsScalar() ? Classify(element) : Scalar{};
      if (s.kind != Scalar::Kind::kInteger && s.kind != Scalar::Kind::kNumber) {
        DefaultsError(key_mark, "'" + path + "': only sequences of finite numbers are supported, "
                                "got " + Describe(element));
      }
      node.numbers.push_back(s.number);
    }
    return node;
  }
  const Scalar s = Classify(value);
  switch (s.kind) {
    case Scalar::Kind::kNull:
      DefaultsError(key_mark, "'" + path + "' has no value; every key needs a typed default");
    case Scalar::Kind::kNonFinite:
      DefaultsError(key_mark, "'" + path + "' is not a finite number");
    case Scalar::Kind::kBool:
      node.type = Type::kBool;
      node.boolean = s.boolean;
      break;
    case Scalar::Kind::kInteger:
      if (s.integer < std::numeric_limits<int>::min() ||
          s.integer > std::numeric_limits<int>::max()) {
        DefaultsError(key_mark, "'" + path + "' is out of range for an int");
      }
      node.type = Type::kInteger;
      node.integer = static_cast<int>(s.integer);
      break;
    case Scalar::Kind::kNumber:
      node.type = Type::kNumber;
      node.number = s.number;
      break;
    case Scalar::Kind::kString:
      node.type = Type::kString;
      node.text = value.Scalar();
      break;
  }
  return node;
}

// ---- overlays ------------------------------------------------------------------------------

// Where overlay values come from: a file (messages say FILE:LINE) or a --set (fixed text).
struct Source {
  std::string file;
  std::string fixed;

  std::string At(const YAML::Mark& mark) const {
    if (!fixed.empty()) return fixed;
    if (mark.line < 0) return file;
    return file + ":" + std::to_string(mark.line + 1);
  }
};

class Overlay {
 public:
  Overlay(const Node& schema_root, std::string prefix, Source source)
      : schema_root_(schema_root), prefix_(std::move(prefix)), source_(std::move(source)) {}

  // Finds the node at the dotted `path` below `start` (whose full path is `start_path`).
  Node& Resolve(Node& start, const std::string& start_path, std::string_view path,
                const YAML::Mark& mark) const {
    const std::string full = Join(start_path, path);
    const std::vector<std::string> parts = SplitPath(path);
    if (parts.empty()) Fail(mark, "malformed config key '" + full + "'");
    Node* node = &start;
    for (const std::string& part : parts) {
      Node* child = node->type == Type::kMap ? node->Child(part) : nullptr;
      if (child == nullptr) {
        Fail(mark, "unknown config key '" + full + "'" + Suggestion(full, schema_root_, prefix_));
      }
      node = child;
    }
    return *node;
  }

  void Assign(Node& dst, const YAML::Node& value, const std::string& path,
              const YAML::Mark& key_mark) {
    const YAML::Mark mark = value.IsNull() || value.Mark().line < 0 ? key_mark : value.Mark();
    if (dst.type != Type::kMap) {
      // One source gives each key once: `a: 1` twice, or `a.b: 1` beside `a: {b: 2}`.
      const auto [it, added] = assigned_.emplace(path, source_.At(key_mark));
      if (!added) Fail(key_mark, "config key '" + path + "' is given twice (also at " + it->second + ")");
    }
    if (dst.type == Type::kMap) {
      if (value.IsNull()) return;
      if (!value.IsMap()) TypeError(mark, path, dst.type, value);
      for (auto it = value.begin(); it != value.end(); ++it) {
        const YAML::Node key = it->first;  // a copy: the iterator yields temporaries
        if (!key.IsScalar()) Fail(key.Mark(), "config keys under '" + path + "' must be strings");
        Node& child = Resolve(dst, path, key.Scalar(), key.Mark());
        Assign(child, it->second, Join(path, key.Scalar()), key.Mark());
      }
      dst.origin = source_.At(key_mark);
      return;
    }
    if (dst.type == Type::kNumbers) {
      if (!value.IsSequence()) TypeError(mark, path, dst.type, value);
      std::vector<double> numbers;
      for (std::size_t i = 0; i < value.size(); ++i) {
        const YAML::Node element = value[i];
        const Scalar s = element.IsScalar() ? Classify(element) : Scalar{};
        if (s.kind == Scalar::Kind::kNonFinite) NonFinite(mark, path + "[" + std::to_string(i) +
                                                                    "]", element);
        if (s.kind != Scalar::Kind::kInteger && s.kind != Scalar::Kind::kNumber) {
          Fail(mark, "config key '" + path + "' expects a sequence of numbers, element " +
                         std::to_string(i) + " is " + Describe(element));
        }
        numbers.push_back(s.number);
      }
      dst.numbers = std::move(numbers);
      dst.origin = source_.At(mark);
      return;
    }
    if (!value.IsScalar()) TypeError(mark, path, dst.type, value);
    const Scalar s = Classify(value);
    switch (dst.type) {
      case Type::kNumber:
        if (s.kind == Scalar::Kind::kNonFinite) NonFinite(mark, path, value);
        if (s.kind != Scalar::Kind::kNumber && s.kind != Scalar::Kind::kInteger) {
          TypeError(mark, path, dst.type, value);
        }
        dst.number = s.number;
        break;
      case Type::kInteger:
        if (s.kind != Scalar::Kind::kInteger) TypeError(mark, path, dst.type, value);
        if (s.integer < std::numeric_limits<int>::min() ||
            s.integer > std::numeric_limits<int>::max()) {
          Fail(mark, "config key '" + path + "' expects an integer, got " + value.Scalar() +
                         " (out of range)");
        }
        dst.integer = static_cast<int>(s.integer);
        break;
      case Type::kBool:
        if (s.kind != Scalar::Kind::kBool) TypeError(mark, path, dst.type, value);
        dst.boolean = s.boolean;
        break;
      case Type::kString:
        if (s.kind == Scalar::Kind::kNull) TypeError(mark, path, dst.type, value);
        dst.text = value.Scalar();
        break;
      case Type::kNumbers:
      case Type::kMap:
        break;  // handled above
    }
    dst.origin = source_.At(mark);
  }

  [[noreturn]] void Fail(const YAML::Mark& mark, const std::string& message) const {
    throw ConfigError(source_.At(mark) + ": " + message);
  }

 private:
  [[noreturn]] void TypeError(const YAML::Mark& mark, const std::string& path, Type expected,
                              const YAML::Node& value) const {
    Fail(mark, "config key '" + path + "' expects " + std::string(TypeName(expected)) + ", got " +
                   Describe(value));
  }
  [[noreturn]] void NonFinite(const YAML::Mark& mark, const std::string& path,
                              const YAML::Node& value) const {
    Fail(mark, "config key '" + path + "' expects a finite number, got '" + value.Scalar() +
                   "' (NaN, infinity and out-of-range numbers are not allowed)");
  }

  const Node& schema_root_;
  std::string prefix_;
  Source source_;
  std::map<std::string, std::string> assigned_;  // leaf path -> where it was first given
};

}  // namespace

// ---- Config --------------------------------------------------------------------------------


Config::Config() : node_(std::make_shared<Node>()) {}

Config::Config(std::shared_ptr<const Node> node, std::string prefix)
    : node_(std::move(node)), prefix_(std::move(prefix)) {}

Config Config::FromDefaults(std::string_view defaults_yaml) {
  YAML::Node root;
  try {
    root = YAML::Load(std::string(defaults_yaml));
  } catch (const YAML::Exception& e) {
    DefaultsError(e.mark, "YAML syntax error: " + e.msg);
  }
  if (root.IsNull()) return Config();
  if (!root.IsMap()) DefaultsError(root.Mark(), "the defaults must be a map of keys");
  return Config(std::make_shared<Node>(BuildDefault(root, "", root.Mark())), "");
}

void Config::MergeFile(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw ConfigError("cannot read config file '" + path.string() + "': it is a directory");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError("cannot read config file '" + path.string() + "'");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ConfigError("cannot read config file '" + path.string() + "'");
  Merge(text.str(), path.string(), /*empty_ok=*/false);
}

void Config::MergeYaml(std::string_view yaml_text, std::string_view source_name) {
  Merge(yaml_text, source_name, /*empty_ok=*/true);
}

void Config::Merge(std::string_view yaml_text, std::string_view source_name, bool empty_ok) {
  const Source source{std::string(source_name), ""};
  YAML::Node root;
  try {
    root = YAML::Load(std::string(yaml_text));
  } catch (const YAML::Exception& e) {
    throw ConfigError(source.At(e.mark) + ": YAML syntax error: " + e.msg);
  }
  if (root.IsNull()) {
    if (empty_ok) return;  // text from code: nothing to change
    throw ConfigError(source.file + ": the config file holds no keys (it is empty or only comments)");
  }
  if (!root.IsMap()) {
    throw ConfigError(source.At(root.Mark()) + ": expected a map of config keys, got " +
                      Describe(root));
  }
  Node updated = *node_;
  Overlay overlay(*node_, prefix_, source);
  const std::string origin = updated.origin;
  overlay.Assign(updated, root, prefix_, root.Mark());
  updated.origin = origin;
  node_ = std::make_shared<const Node>(std::move(updated));
}

void Config::Set(std::string_view path, std::string_view value_text, std::string_view origin) {
  const std::string where = origin.empty()
                                ? "--set " + std::string(path) + "=" + std::string(value_text)
                                : std::string(origin);
  Overlay overlay(*node_, prefix_, Source{"", where});
  YAML::Node value;
  try {
    value = YAML::Load(std::string(value_text));
  } catch (const YAML::Exception& e) {
    overlay.Fail(YAML::Mark::null_mark(), "cannot parse the value: " + e.msg);
  }
  Node updated = *node_;
  Node& target = overlay.Resolve(updated, prefix_, path, YAML::Mark::null_mark());
  overlay.Assign(target, value, Join(prefix_, path), YAML::Mark::null_mark());
  node_ = std::make_shared<const Node>(std::move(updated));
}

const internal::ConfigNode& Config::Lookup(std::string_view path, const char* getter) const {
  const std::vector<std::string> parts = SplitPath(path);
  const Node* node = parts.empty() ? nullptr : node_.get();
  for (const std::string& part : parts) {
    node = node->type == Type::kMap ? node->Child(part) : nullptr;
    if (node == nullptr) break;
  }
  if (node == nullptr) {
    throw std::logic_error(std::string("Config::") + getter + "('" + Join(prefix_, path) +
                           "'): no such key in the defaults");
  }
  return *node;
}

namespace {
[[noreturn]] void WrongType(const char* getter, const std::string& path, Type actual) {
  throw std::logic_error(std::string("Config::") + getter + "('" + path + "'): the key holds " +
                         std::string(TypeName(actual)));
}
}  // namespace

bool Config::Has(std::string_view path) const {
  const std::vector<std::string> parts = SplitPath(path);
  const Node* node = parts.empty() ? nullptr : node_.get();
  for (const std::string& part : parts) {
    node = node->type == Type::kMap ? node->Child(part) : nullptr;
    if (node == nullptr) return false;
  }
  return node != nullptr;
}

double Config::GetDouble(std::string_view path) const {
  const Node& node = Lookup(path, "GetDouble");
  if (node.type == Type::kInteger) return node.integer;
  if (node.type != Type::kNumber) WrongType("GetDouble", Join(prefix_, path), node.type);
  return node.number;
}

int Config::GetInt(std::string_view path) const {
  const Node& node = Lookup(path, "GetInt");
  if (node.type != Type::kInteger) WrongType("GetInt", Join(prefix_, path), node.type);
  return node.integer;
}

bool Config::GetBool(std::string_view path) const {
  const Node& node = Lookup(path, "GetBool");
  if (node.type != Type::kBool) WrongType("GetBool", Join(prefix_, path), node.type);
  return node.boolean;
}

std::string Config::GetString(std::string_view path) const {
  const Node& node = Lookup(path, "GetString");
  if (node.type != Type::kString) WrongType("GetString", Join(prefix_, path), node.type);
  return node.text;
}

std::vector<double> Config::GetDoubles(std::string_view path) const {
  const Node& node = Lookup(path, "GetDoubles");
  if (node.type != Type::kNumbers) WrongType("GetDoubles", Join(prefix_, path), node.type);
  return node.numbers;
}

Config Config::Sub(std::string_view path) const {
  const Node& node = Lookup(path, "Sub");
  if (node.type != Type::kMap) WrongType("Sub", Join(prefix_, path), node.type);
  // Aliasing constructor: shares ownership of the whole tree, points at the subtree.
  return Config(std::shared_ptr<const Node>(node_, &node), Join(prefix_, path));
}

std::vector<std::string> Config::Keys() const { return node_->keys; }

std::vector<std::string> Config::LeafPaths() const {
  std::vector<std::string> all, leaves;
  CollectPaths(*node_, "", &all);
  for (const std::string& path : all) {
    if (Lookup(path, "LeafPaths").type != Type::kMap) leaves.push_back(path);
  }
  return leaves;
}

std::string_view Config::TypeOf(std::string_view path) const {
  return TypeName(Lookup(path, "TypeOf").type);
}

std::string Config::ValueText(std::string_view path) const {
  Node map;
  map.keys.push_back("v");
  map.children.push_back(Lookup(path, "ValueText"));
  const std::string line = internal::WriteYaml(map);  // "v: <value>\n"
  return line.substr(3, line.size() - 4);
}

std::string Config::Where(std::string_view path) const { return Lookup(path, "Where").origin; }

void Config::ThrowInvalid(std::string_view path, std::string_view why) const {
  const std::string key = Join(prefix_, path);
  throw ConfigError(Where(path) + ": invalid value for config key '" + key + "': " + std::string(why), key,
                    Where(path), std::string(why));
}

std::string Config::ToYaml() const { return internal::WriteYaml(*node_); }

}  // namespace spinner::study