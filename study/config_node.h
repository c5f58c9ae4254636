#pragma once

/// @file
/// Internal to Config (config.h/.cc): the typed value tree, YAML 1.2 scalar classification and
/// the YAML writer -- everything about configuration values that needs no YAML parser.
/// Not for use outside study/.

#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace spinner::study::internal {

/// One value of the tree; its type is fixed by the defaults.
struct ConfigNode {
  enum class Type { kNumber, kInteger, kBool, kString, kNumbers, kMap };

  Type type = Type::kMap;
  double number = 0.0;
  int integer = 0;
  bool boolean = false;
  std::string text;
  std::vector<double> numbers;
  std::vector<std::string> keys;  // kMap: in the order of the defaults
  std::vector<ConfigNode> children;  // kMap: children[i] is the value of keys[i]
  std::string origin = "defaults";

  const ConfigNode* Child(std::string_view key) const {
    for (std::size_t i = 0; i < keys.size(); ++i) {
      if (keys[i] == key) return &children[i];
    }
    return nullptr;
  }
  ConfigNode* Child(std::string_view key) {
    return const_cast<ConfigNode*>(std::as_const(*this).Child(key));
  }
};

/// "a number", "an integer", ... for messages.
std::string_view TypeName(ConfigNode::Type type);

/// "a" + "b.c" -> "a.b.c"; either side may be empty.
std::string Join(std::string_view prefix, std::string_view path);

/// "a.b.c" -> {"a", "b", "c"}; empty if the path is empty or has an empty component.
std::vector<std::string> SplitPath(std::string_view path);

/// Appends the full path of every key below `node` (maps and leaves), depth first.
void CollectPaths(const ConfigNode& node, const std::string& prefix,
                  std::vector<std::string>* out);

/// What a scalar's text means under YAML 1.2's core schema.
struct Scalar {
  enum class Kind { kNull, kBool, kInteger, kNumber, kNonFinite, kString };
  Kind kind = Kind::kString;
  double number = 0.0;    ///< kInteger and kNumber
  long long integer = 0;  ///< kInteger
  bool boolean = false;   ///< kBool
};

/// Classifies scalar text: null (~, null, empty), bool (true/True/TRUE, false/...), integer
/// (decimal, optional sign), finite number, non-finite (.nan, nan, .inf, -inf, infinity,
/// overflow like 1e999), otherwise string. `quoted` scalars are always strings.
Scalar ClassifyScalar(const std::string& text, bool quoted);

/// The map `node` as block-style YAML: numbers in shortest round-trip form with a '.' or 'e'
/// (so they read back as numbers), strings plain when that reads back as the same string and
/// double-quoted otherwise, empty maps as {}.
std::string WriteYaml(const ConfigNode& node);

}  // namespace spinner::study::internal
