#include "spinner/study/archive.h"

#include <arpa/inet.h>
#include <netinet/in.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <stdexcept>
#include <utility>

namespace spinner::study {
namespace {

std::string Number(double v) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), v);
  return std::string(buffer, result.ptr);
}

std::string JoinNames(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

Range Make(double lo, double hi, bool lo_open, bool hi_open) {
  if (!(lo <= hi)) {
    throw std::logic_error("study::Range: lo " + Number(lo) + " is above hi " + Number(hi));
  }
  return Range{lo, hi, lo_open, hi_open};
}

}  // namespace

// ---- checks ------------------------------------------------------------------------------

bool Range::Contains(double v) const {
  return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
}

std::string Range::ToString() const {
  return (lo_open ? "(" : "[") + Number(lo) + ", " + Number(hi) + (hi_open ? ")" : "]");
}

Range Positive(double max) { return Make(0.0, max, true, false); }
Range NonNegative(double max) { return Make(0.0, max, false, false); }
Range Between(double lo, double hi) { return Make(lo, hi, false, false); }
Range Above(double lo, double hi) { return Make(lo, hi, true, false); }

bool Length::Contains(std::size_t n) const {
  return n % multiple == 0 && n / multiple >= min && n / multiple <= max;
}

std::string Length::ToString() const {
  const std::string group = multiple == 1   ? "number"
                            : multiple == 2 ? "pair"
                            : multiple == 3 ? "triple"
                                            : "group";
  const std::string tail = multiple == 1   ? ""
                           : multiple <= 3 ? " of numbers"
                                           : " of " + std::to_string(multiple) + " numbers";
  const auto count = [&](std::size_t n) {
    return std::to_string(n) + " " + group + (n == 1 ? "" : "s") + tail;
  };
  if (min == max) return count(min);
  if (max == std::numeric_limits<std::size_t>::max()) return "at least " + count(min);
  return std::to_string(min) + " to " + count(max);
}

Length Exactly(std::size_t n) { return Length{n, n, 1}; }
Length Lengths(std::size_t min, std::size_t max) { return Length{min, max, 1}; }
Length Groups(std::size_t size, std::size_t min, std::size_t max) { return Length{min, max, size}; }

OneOf::OneOf(std::vector<std::string> n) : names(std::move(n)) {}

TextRule IpAddress() {
  return {"a numeric IPv4 or IPv6 address", [](const std::string& text) -> std::string {
            unsigned char buffer[sizeof(in6_addr)];
            if (inet_pton(AF_INET, text.c_str(), buffer) == 1 ||
                inet_pton(AF_INET6, text.c_str(), buffer) == 1) {
              return "";
            }
            return "must be a numeric IPv4 or IPv6 address, got '" + text + "'";
          }};
}

TextRule HexBytes(std::size_t bytes, bool empty_ok) {
  const std::string what = std::to_string(2 * bytes) + " hex digits (a " + std::to_string(bytes) +
                           "-byte key)" + (empty_ok ? " or empty" : "");
  return {what, [bytes, empty_ok, what](const std::string& text) -> std::string {
            if (text.empty() && empty_ok) return "";
            const bool hex = std::all_of(text.begin(), text.end(), [](char c) {
              return std::isxdigit(static_cast<unsigned char>(c)) != 0;
            });
            if (text.size() == 2 * bytes && hex) return "";
            return "must be " + what + ", got " + std::to_string(text.size()) + " characters";
          }};
}

// ---- Archive -------------------------------------------------------------------------------

Archive::Archive(const Config& config) : config_(config) {}

Archive::Archive(Archive* root, Config config) : config_(std::move(config)), root_(root) {}

Archive Archive::Sub(std::string_view prefix) { return Archive(&Root(), config_.Sub(prefix)); }

void Archive::Mark(std::string_view key, std::string what) {
  const std::string full = FullKey(key);
  if (!config_.Has(key)) throw std::logic_error("study::Archive: no config key '" + full + "' in the defaults");
  if (!Root().visited_.insert(full).second) {
    throw std::logic_error("study::Archive: config key '" + full + "' is visited twice");
  }
  Root().entries_.push_back({full, std::move(what)});
}

std::string Archive::FullKey(std::string_view key) const {
  return config_.prefix().empty() ? std::string(key) : config_.prefix() + "." + std::string(key);
}

void Archive::Invalid(std::string_view key, const std::string& why) const {
  config_.ThrowInvalid(key, why);
}

void Archive::Blame(const std::vector<std::string>& keys, const std::string& why) const {
  for (const std::string& key : keys) {
    if (config_.Where(key) != "defaults") Invalid(key, why);
  }
  Invalid(keys.front(), why);
}

void Archive::CheckNumber(std::string_view key, double value, const Range& range) const {
  if (!range.Contains(value)) Invalid(key, "must be in " + range.ToString() + ", got " + Number(value));
}

void Archive::Visit(std::string_view key, double* field, const Range& range) {
  Mark(key, "a number in " + range.ToString());
  const double v = config_.GetDouble(key);
  CheckNumber(key, v, range);
  *field = v;
}

void Archive::Visit(std::string_view key, int* field, const Range& range) {
  Mark(key, "an integer in " + range.ToString());
  const int v = config_.GetInt(key);
  CheckNumber(key, v, range);
  *field = v;
}

void Archive::Visit(std::string_view key, bool* field) {
  Mark(key, "true or false");
  *field = config_.GetBool(key);
}

void Archive::Visit(std::string_view key, std::string* field, const OneOf& names) {
  Mark(key, "one of: " + JoinNames(names.names));
  const std::string v = config_.GetString(key);
  if (std::find(names.names.begin(), names.names.end(), v) == names.names.end()) {
    Invalid(key, "must be one of " + JoinNames(names.names) + ", got '" + v + "'");
  }
  *field = v;
}

void Archive::Visit(std::string_view key, std::string* field, const TextRule& rule) {
  Mark(key, rule.what);
  const std::string v = config_.GetString(key);
  const std::string problem = rule.problem(v);
  if (!problem.empty()) Invalid(key, problem);
  *field = v;
}

void Archive::Visit(std::string_view key, std::vector<double>* field, const Range& range,
                    const Length& length) {
  Mark(key, length.ToString() + ", each in " + range.ToString());
  std::vector<double> v = config_.GetDoubles(key);
  if (!length.Contains(v.size())) {
    Invalid(key, "needs " + length.ToString() + ", got " + std::to_string(v.size()));
  }
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!range.Contains(v[i])) {
      Invalid(key, "element " + std::to_string(i) + " must be in " + range.ToString() + ", got " +
                       Number(v[i]));
    }
  }
  *field = std::move(v);
}

void Archive::Check(std::string_view key, const Range& range) {
  double scratch = 0.0;
  Visit(key, &scratch, range);
}

void Archive::Check(std::string_view key, const Range& range, const Length& length) {
  std::vector<double> scratch;
  Visit(key, &scratch, range, length);
}

void Archive::Check(std::string_view key, const OneOf& names) {
  std::string scratch;
  Visit(key, &scratch, names);
}

void Archive::Check(std::string_view key) {
  bool scratch = false;
  Visit(key, &scratch);
}

void Archive::Require(std::string_view key, bool ok, std::string_view why) {
  Require(std::vector<std::string>{std::string(key)}, ok, why);
}

void Archive::Require(const std::vector<std::string>& keys, bool ok, std::string_view why) {
  if (keys.empty()) throw std::logic_error("study::Archive::Require: no key");
  Root().entries_.push_back({FullKey(keys.front()), "rule: " + std::string(why)});
  if (ok) return;
  Blame(keys, std::string(why));
}

void Archive::RequireValid(const std::vector<std::string>& keys, std::string_view what,
                           const std::function<void()>& check) {
  std::string problem;
  try {
    check();
  } catch (const std::invalid_argument& e) {
    problem = e.what();
  }
  if (keys.empty()) throw std::logic_error("study::Archive::RequireValid: no key");
  Root().entries_.push_back({FullKey(keys.front()), "rule: " + std::string(what)});
  if (!problem.empty()) Blame(keys, problem);
}

void Archive::Load(const std::vector<std::string>& subtrees, const std::function<void()>& load) {
  try {
    load();
  } catch (const ConfigError& e) {
    if (e.key().empty() || e.origin() != "defaults") throw;
    for (const std::string& subtree : subtrees) {
      if (!config_.Has(subtree)) continue;
      const Config sub = config_.Sub(subtree);
      for (const std::string& path : sub.LeafPaths()) {
        if (sub.Where(path) == "defaults") continue;
        sub.ThrowInvalid(path, "with it, config key '" + e.key() + "' (its default) " + e.why());
      }
    }
    throw;
  }
}

void Archive::Finish() const {
  for (const std::string& path : config_.LeafPaths()) {
    const std::set<std::string>& visited = root_ != nullptr ? root_->visited_ : visited_;
    if (visited.count(FullKey(path)) == 0) {
      throw std::logic_error("study::Archive: config key '" + FullKey(path) +
                             "' has no Visit or Check (every key needs its range)");
    }
  }
}

}  // namespace spinner::study
