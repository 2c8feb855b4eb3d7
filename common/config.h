// YAML configuration read in one place: typed getters that record every key they read, dotted-path
// overrides (--set KEY=VALUE), and a final check that every key in the file was used
// (unknown keys are errors, as Cartographer's lua_parameter_dictionary checks).
#pragma once

#include <optional>
#include <set>
#include <string>
#include <unordered_map>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace wheelslam::common {

class Config {
 public:
  /// An empty config (all defaults); `source` names it in errors.
  explicit Config(std::string source = "<defaults>");
  /// Throws ConfigError for a missing file or malformed YAML, naming the file (and line).
  static Config FromFile(const std::string& path);
  static Config FromString(const std::string& yaml, const std::string& source);

  /// Applies "a.b.c=value"; the value is parsed as a YAML scalar. Throws ConfigError when the
  /// assignment has no '=' or the path runs through a scalar. Unknown keys are caught later, by
  /// CheckAllKeysUsed().
  void Override(const std::string& assignment);

  // Typed getters: return the value at the dotted key, or `fallback` when absent; record the
  // key as used and its effective value. Throw ConfigError naming source and key when the value
  // has the wrong type.
  double GetDouble(const std::string& key, double fallback);
  int GetInt(const std::string& key, int fallback);
  bool GetBool(const std::string& key, bool fallback);
  std::string GetString(const std::string& key, const std::string& fallback);
  /// A path: relative paths are resolved against the config file's folder; "" stays "".
  std::string GetPath(const std::string& key, const std::string& fallback);
  /// A list of paths (absent: empty), each resolved as GetPath resolves one.
  std::vector<std::string> GetPathList(const std::string& key);
  /// The raw scalar text of a key (used for values that are a number or a word, e.g. "file").
  std::optional<std::string> GetScalar(const std::string& key);
  /// Records an effective value for a key read through GetScalar.
  void RecordEffective(const std::string& key, const YAML::Node& value);
  /// A list value (a YAML sequence, e.g. `points: [[0, 0], [330, 0]]`): recorded as used and as
  /// its effective value; nullopt when absent. Throws ConfigError when the key holds a scalar or a
  /// section. The caller checks the elements (naming the key and the element index in errors).
  std::optional<YAML::Node> GetList(const std::string& key);
  /// Names of the children of the section at `key`, in file order (for named collections such
  /// as `roads: {north: {...}, south: {...}}`); empty when absent. Records nothing: the caller
  /// reads each child's keys through the getters, so unknown children are still caught.
  std::vector<std::string> SectionKeys(const std::string& key) const;

  bool Has(const std::string& key) const;
  /// True when the key is present and holds a list (for keys that take a word or a list).
  bool IsList(const std::string& key) const;
  /// Throws ConfigError naming the first key of the file that no getter read, with the read key
  /// it is closest to ("did you mean frontend.particles?"), or saying that it is a section whose
  /// keys were read (`--set frontend.map=3`).
  void CheckAllKeysUsed() const;

  /// Every key read so far with its effective value: loadable again with FromFile.
  const YAML::Node& Effective() const { return effective_; }
  std::string EffectiveYaml() const;
  const std::string& source() const { return source_; }

  /// "SOURCE: key K: MESSAGE" as a ConfigError.
  [[noreturn]] void Fail(const std::string& key, const std::string& message) const;

 private:
  std::optional<YAML::Node> Find(const std::string& key) const;
  void BuildIndex() const;
  YAML::Node Scalar(const std::string& key, const char* expected);

  std::string source_;
  std::string base_dir_;  ///< the config file's folder: GetPath reads relative paths from it
  YAML::Node root_;
  /// Every section and value of root_ by its dotted path, so that a getter finds its key in
  /// constant time (yaml-cpp searches a mapping's keys one by one: reading 300 keys of a file of
  /// 100000 was quadratic); built on the first lookup, again after Override.
  mutable std::unordered_map<std::string, YAML::Node> index_;
  mutable bool index_built_ = false;
  YAML::Node effective_;
  std::set<std::string> used_;
};

/// Splits "a.b.c" into {"a","b","c"}.
std::vector<std::string> SplitKey(const std::string& key);

}  // namespace wheelslam::common
