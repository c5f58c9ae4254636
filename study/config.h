#pragma once

/// @file
/// Config: the typed configuration tree of a study.
///
/// A study declares its parameters once, as YAML text with a default for every key. That text
/// fixes the *schema*: the set of keys and the type of each value. Users then overlay files
/// (`--config FILE`) and single values (`--set a.b.c=value`); an overlay can change values but
/// never add keys or change types.
///
/// Value types, inferred from the defaults:
///   number     `mass: 1.15`       finite double; an integer literal is accepted on overlay
///   integer    `trials: 3`        int; `3.5` is rejected
///   bool       `enabled: true`    true/false (also True/TRUE/False/FALSE)
///   string     `scene: garage`    any scalar (its text); quote it to keep `"3"` or `"true"`
///   numbers    `J: [5.59, 5.77]`  sequence of finite numbers, any length on overlay
///   map        `plant: {...}`     merged key by key; an empty/null map entry changes nothing
///
/// User input errors throw ConfigError with a one-line message that names the key and where
/// the value came from:
///   `my.yaml:7: unknown config key 'plant.masss'; did you mean 'plant.mass'?`
///   `my.yaml:3: config key 'plant.mass' expects a number, got string 'heavy'`
///   `--set plant.mass=nan: config key 'plant.mass' expects a finite number, got 'nan' ...`
/// NaN and infinity (`.nan`, `nan`, `.inf`, `1e999`, ...) are rejected where a number enters.
/// A key in a file may also be a dotted path (`plant.mass: 1.2` at top level). One file gives
/// each key once: a key given twice (`mass: 1` twice, or `plant.mass` beside `plant: {mass}`)
/// is an error naming both places.
/// Overlays are all-or-nothing: after a throw the Config is unchanged.
///
/// Program errors throw std::logic_error naming the path: asking a getter for a key that is not
/// in the defaults, or for the wrong type (GetInt on a number), or defaults that are not valid
/// (no YAML, a null value, NaN, a sequence of strings).
///
/// A Config has value semantics; copies share storage until one of them is modified. Sub()
/// returns a view of a subtree whose paths and messages keep the full path from the root.
/// yaml-cpp stays inside config.cc.

#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace spinner::study {

namespace internal {
struct ConfigNode;  // spinner/study/config_node.h (internal)
}  // namespace internal

/// Bad user configuration (a file or a --set value). The message is one line. An error about
/// one key's value (Config::ThrowInvalid) also carries the key, where its value came from, and
/// why it is invalid, so that a caller can name the key the user wrote instead (Archive::Load).
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
  ConfigError(const std::string& message, std::string key, std::string origin, std::string why)
      : std::runtime_error(message), key_(std::move(key)), origin_(std::move(origin)), why_(std::move(why)) {}

  const std::string& key() const { return key_; }        ///< full path, or "" if not one key's value
  const std::string& origin() const { return origin_; }  ///< `defaults`, `FILE:LINE` or `--set k=v`
  const std::string& why() const { return why_; }

 private:
  std::string key_, origin_, why_;
};

class Config {
 public:
  /// An empty map: no keys.
  Config();

  /// Builds the tree (schema and values) from a study's built-in defaults.
  /// @throws std::logic_error if the text is not valid YAML or holds an unsupported value.
  static Config FromDefaults(std::string_view defaults_yaml);

  /// Overlays the YAML file at `path`. Errors carry `path:line:`. A directory, a file that
  /// cannot be read and a file with no keys (empty or only comments) are errors too.
  void MergeFile(const std::filesystem::path& path);

  /// Overlays YAML text; `source_name` stands in for the file name in messages. Empty text
  /// changes nothing.
  void MergeYaml(std::string_view yaml_text, std::string_view source_name);

  /// Overlays one value: `value_text` is a YAML scalar or flow sequence (`[1, 2, 3]`).
  /// Errors start with `origin`, which defaults to `--set <path>=<value_text>`.
  void Set(std::string_view path, std::string_view value_text, std::string_view origin = {});

  /// True if `path` (dotted, relative to this view) names a key of the defaults.
  bool Has(std::string_view path) const;

  double GetDouble(std::string_view path) const;  ///< number or integer key
  int GetInt(std::string_view path) const;        ///< integer key
  bool GetBool(std::string_view path) const;
  std::string GetString(std::string_view path) const;
  std::vector<double> GetDoubles(std::string_view path) const;

  /// A view of the map at `path`; its getters take paths relative to it.
  Config Sub(std::string_view path) const;

  /// The keys of the map this Config views, in the order of the defaults.
  std::vector<std::string> Keys() const;

  /// Every value below this view (not the maps), as dotted paths relative to it, depth first
  /// in the order of the defaults.
  std::vector<std::string> LeafPaths() const;

  /// "a number", "an integer", "a bool", "a string", "a sequence of numbers" or "a map".
  std::string_view TypeOf(std::string_view path) const;

  /// The value at `path` as ToYaml writes it (`1.15`, `[1.0, 2.0]`, `garage`).
  std::string ValueText(std::string_view path) const;

  /// Where the value at `path` came from: `defaults`, `FILE:LINE`, or `--set k=v`.
  std::string Where(std::string_view path) const;

  /// For a study's own validation of a value (e.g. a mass must be positive): throws
  /// ConfigError `<Where(path)>: invalid value for config key '<full path>': <why>`.
  [[noreturn]] void ThrowInvalid(std::string_view path, std::string_view why) const;

  /// The full path of this view's root ("" for the root itself).
  const std::string& prefix() const { return prefix_; }

  /// The effective values of this view as block-style YAML that MergeYaml reads back.
  std::string ToYaml() const;

 private:
  using Node = internal::ConfigNode;
  Config(std::shared_ptr<const Node> node, std::string prefix);

  const Node& Lookup(std::string_view path, const char* getter) const;
  void Merge(std::string_view yaml_text, std::string_view source_name, bool empty_ok);

  // A map node, never modified in place (overlays build a new tree), so copies and Sub views
  // can share it; a Sub view aliases into its parent's tree.
  std::shared_ptr<const Node> node_;
  std::string prefix_;          // full path of node_ from the root: "" or "a.b"
};

}  // namespace spinner::study
