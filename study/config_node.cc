#include "spinner/study/config_node.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <initializer_list>

namespace spinner::study::internal {

using Type = ConfigNode::Type;

std::string_view TypeName(Type type) {
  switch (type) {
    case Type::kNumber: return "a number";
    case Type::kInteger: return "an integer";
    case Type::kBool: return "a bool";
    case Type::kString: return "a string";
    case Type::kNumbers: return "a sequence of numbers";
    case Type::kMap: return "a map";
  }
  return "?";
}

std::string Join(std::string_view prefix, std::string_view path) {
  if (prefix.empty()) return std::string(path);
  if (path.empty()) return std::string(prefix);
  return std::string(prefix) + "." + std::string(path);
}

// Splits "a.b.c"; an empty component makes the path malformed (returns an empty vector).
std::vector<std::string> SplitPath(std::string_view path) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = path.find('.', start);
    const std::string_view part =
        path.substr(start, dot == std::string_view::npos ? std::string_view::npos : dot - start);
    if (part.empty()) return {};
    parts.emplace_back(part);
    if (dot == std::string_view::npos) return parts;
    start = dot + 1;
  }
}

void CollectPaths(const ConfigNode& node, const std::string& prefix,
                  std::vector<std::string>* out) {
  for (std::size_t i = 0; i < node.keys.size(); ++i) {
    const std::string path = Join(prefix, node.keys[i]);
    out->push_back(path);
    if (node.children[i].type == Type::kMap) CollectPaths(node.children[i], path, out);
  }
}

// ---- scalars -------------------------------------------------------------------------------

namespace {

bool IsOneOf(const std::string& s, std::initializer_list<const char*> words) {
  return std::any_of(words.begin(), words.end(), [&](const char* w) { return s == w; });
}

}  // namespace

Scalar ClassifyScalar(const std::string& s, bool quoted) {
  Scalar out;
  if (quoted) return out;
  if (IsOneOf(s, {"", "~", "null", "Null", "NULL"})) {
    out.kind = Scalar::Kind::kNull;
    return out;
  }
  if (IsOneOf(s, {"true", "True", "TRUE", "false", "False", "FALSE"})) {
    out.kind = Scalar::Kind::kBool;
    out.boolean = s[0] == 't' || s[0] == 'T';
    return out;
  }
  const char* begin = s.data();
  const char* const end = s.data() + s.size();
  const bool plus = *begin == '+';
  if (plus) ++begin;
  if (begin == end || (plus && (*begin == '+' || *begin == '-'))) return out;
  {
    long long value = 0;
    const auto [ptr, ec] = std::from_chars(begin, end, value);
    if (ec == std::errc() && ptr == end) {
      out.kind = Scalar::Kind::kInteger;
      out.integer = value;
      out.number = static_cast<double>(value);
      return out;
    }
  }
  // NaN and infinity, in YAML's spelling (.nan, -.inf) and in C's (nan, inf, infinity).
  std::string lower;
  for (const char* p = begin; p != end; ++p) {
    lower += static_cast<char>(std::tolower(static_cast<unsigned char>(*p)));
  }
  std::string_view word(lower);
  if (!word.empty() && word[0] == '-') word.remove_prefix(1);
  if (!word.empty() && word[0] == '.') word.remove_prefix(1);
  if (word == "inf" || word == "infinity" || word == "nan") {
    out.kind = Scalar::Kind::kNonFinite;
    return out;
  }
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (ptr == end && ec == std::errc::result_out_of_range) {
    out.kind = Scalar::Kind::kNonFinite;
  } else if (ptr == end && ec == std::errc() && std::isfinite(value)) {
    out.kind = Scalar::Kind::kNumber;
    out.number = value;
  }
  return out;
}

// ---- writing -------------------------------------------------------------------------------

namespace {

std::string FormatDouble(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  std::string text(buffer, result.ptr);
  if (text.find_first_of(".e") == std::string::npos) text += ".0";
  return text;
}

std::string Quote(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          static const char kHex[] = "0123456789abcdef";
          out += "\\x";
          out += kHex[(c >> 4) & 0xf];
          out += kHex[c & 0xf];
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

bool IsPlainSafe(const std::string& text, bool is_key) {
  if (text.empty()) return false;
  const bool chars_ok = std::all_of(text.begin(), text.end(), [&](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' ||
           (!is_key && (c == '.' || c == '/'));
  });
  return chars_ok && text[0] != '-' &&
         (is_key || ClassifyScalar(text, false).kind == Scalar::Kind::kString);
}

std::string ScalarText(const ConfigNode& node) {
  switch (node.type) {
    case Type::kNumber: return FormatDouble(node.number);
    case Type::kInteger: return std::to_string(node.integer);
    case Type::kBool: return node.boolean ? "true" : "false";
    case Type::kString: return IsPlainSafe(node.text, false) ? node.text : Quote(node.text);
    case Type::kNumbers: {
      std::string out = "[";
      for (std::size_t i = 0; i < node.numbers.size(); ++i) {
        if (i > 0) out += ", ";
        out += FormatDouble(node.numbers[i]);
      }
      return out + "]";
    }
    case Type::kMap: return "{}";
  }
  return "";
}

void EmitMap(const ConfigNode& node, int indent, std::string* out) {
  for (std::size_t i = 0; i < node.keys.size(); ++i) {
    const ConfigNode& child = node.children[i];
    out->append(static_cast<std::size_t>(indent), ' ');
    *out += IsPlainSafe(node.keys[i], true) ? node.keys[i] : Quote(node.keys[i]);
    *out += ':';
    if (child.type == Type::kMap && !child.keys.empty()) {
      *out += '\n';
      EmitMap(child, indent + 2, out);
    } else {
      *out += ' ' + ScalarText(child) + '\n';
    }
  }
}

}  // namespace

std::string WriteYaml(const ConfigNode& node) {
  if (node.keys.empty()) return "{}\n";
  std::string out;
  EmitMap(node, 0, &out);
  return out;
}

}  // namespace spinner::study::internal
