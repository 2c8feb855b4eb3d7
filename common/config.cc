#include "common/config.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/error.h"
#include "common/trajectory_io.h"
#include "common/yaml_reader.h"

namespace wheelslam::common {
namespace {

void SetAt(YAML::Node node, const std::vector<std::string>& keys, size_t index,
           const YAML::Node& value, const std::string& full_key, const std::string& source) {
  if (node.IsDefined() && !node.IsMap() && !node.IsNull()) {
    const std::string parent = index == 0 ? std::string("the top level") : "'" + keys[index - 1] + "'";
    throw ConfigError(source + ": key " + full_key + ": " + parent + " is a value, not a section");
  }
  if (index + 1 == keys.size()) {
    node[keys[index]] = value;
    return;
  }
  SetAt(node[keys[index]], keys, index + 1, value, full_key, source);
}

void CollectLeaves(const YAML::Node& node, const std::string& prefix,
                   std::vector<std::string>* leaves) {
  if (node.IsMap()) {
    if (node.size() == 0 && !prefix.empty()) leaves->push_back(prefix);
    for (const auto& kv : node) {
      const std::string key = kv.first.as<std::string>();
      CollectLeaves(kv.second, prefix.empty() ? key : prefix + "." + key, leaves);
    }
  } else if (!prefix.empty()) {
    leaves->push_back(prefix);
  }
}

// The shortest decimal text that reads back as the same double (0.05, not 0.050000000000000003).
std::string YamlFloatText(double value) {
  std::string text = common::ShortestText(value);
  // Keep it a float in YAML's eyes (2 -> 2.0), so the effective file reads back with the same type.
  if (text.find_first_of(".eEn") == std::string::npos) text += ".0";
  return text;
}

// Levenshtein distance of a and b, or `limit` when it is at least that (the table is cut off early
// for keys far apart in length).
size_t EditDistance(const std::string& a, const std::string& b, size_t limit) {
  const size_t gap = a.size() > b.size() ? a.size() - b.size() : b.size() - a.size();
  if (gap >= limit) return limit;
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1] ? 1 : 0)});
      diagonal = up;
    }
  }
  return std::min(row[b.size()], limit);
}

}  // namespace

std::vector<std::string> SplitKey(const std::string& key) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(key);
  while (std::getline(in, part, '.')) parts.push_back(part);
  return parts;
}

Config::Config(std::string source) : source_(std::move(source)) {}

Config Config::FromFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open config file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  Config config = FromString(buffer.str(), path);
  config.base_dir_ = std::filesystem::path(path).parent_path().string();
  return config;
}

Config Config::FromString(const std::string& yaml, const std::string& source) {
  Config config(source);
  config.root_ = ReadYaml(yaml, source);
  if (!config.root_.IsMap() && !config.root_.IsNull()) {
    throw ConfigError(source + ": the top level must be a mapping of sections");
  }
  return config;
}

void Config::Override(const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ConfigError("--set " + assignment + ": expected KEY=VALUE");
  }
  const std::string key = assignment.substr(0, eq);
  if (key.front() == '.' || key.back() == '.' || key.find("..") != std::string::npos) {
    throw ConfigError("--set " + key + ": empty part in the dotted key");
  }
  // The same reader as config files: no anchors or aliases, no duplicate or dotted keys.
  YAML::Node value = ReadYaml(assignment.substr(eq + 1), "--set " + key);
  if (value.IsNull()) value = YAML::Node(std::string());
  if (root_.IsNull()) root_ = YAML::Node(YAML::NodeType::Map);
  SetAt(root_, SplitKey(key), 0, value, key, "--set");
  index_built_ = false;
}

void Config::BuildIndex() const {
  index_.clear();
  index_.emplace("", root_);
  // Depth first with fresh handles: assigning one yaml-cpp node to another rebinds the tree.
  std::vector<std::pair<std::string, YAML::Node>> pending{{"", root_}};
  while (!pending.empty()) {
    const auto [prefix, node] = pending.back();
    pending.pop_back();
    if (!node.IsMap()) continue;
    for (const auto& kv : node) {
      const std::string key = prefix.empty() ? kv.first.as<std::string>()
                                             : prefix + "." + kv.first.as<std::string>();
      index_.emplace(key, kv.second);
      pending.emplace_back(key, kv.second);
    }
  }
  index_built_ = true;
}

std::optional<YAML::Node> Config::Find(const std::string& key) const {
  if (!index_built_) BuildIndex();
  const auto it = index_.find(key);
  if (it == index_.end()) return std::nullopt;
  return it->second;
}

bool Config::Has(const std::string& key) const { return Find(key).has_value(); }

bool Config::IsList(const std::string& key) const {
  const std::optional<YAML::Node> node = Find(key);
  return node && node->IsSequence();
}

void Config::Fail(const std::string& key, const std::string& message) const {
  throw ConfigError(source_ + ": key " + key + ": " + message);
}

YAML::Node Config::Scalar(const std::string& key, const char* expected) {
  used_.insert(key);
  std::optional<YAML::Node> node = Find(key);
  if (!node) return YAML::Node();
  if (!node->IsScalar()) Fail(key, std::string("expected ") + expected + ", got a section or list");
  return *node;
}

void Config::RecordEffective(const std::string& key, const YAML::Node& value) {
  if (effective_.IsNull()) effective_ = YAML::Node(YAML::NodeType::Map);
  SetAt(effective_, SplitKey(key), 0, value, key, source_);
}

double Config::GetDouble(const std::string& key, double fallback) {
  YAML::Node node = Scalar(key, "a number");
  double value = fallback;
  if (node.IsDefined() && !node.IsNull()) {
    const std::string text = node.Scalar();
    try {
      size_t used = 0;
      value = std::stod(text, &used);
      if (used != text.size()) throw std::invalid_argument(text);
    } catch (const std::exception&) {
      Fail(key, "expected a number, got '" + text + "'");
    }
    if (!std::isfinite(value)) Fail(key, "expected a finite number, got '" + text + "'");
  }
  RecordEffective(key, YAML::Node(YamlFloatText(value)));
  return value;
}

int Config::GetInt(const std::string& key, int fallback) {
  YAML::Node node = Scalar(key, "an integer");
  long long value = fallback;
  if (node.IsDefined() && !node.IsNull()) {
    const std::string text = node.Scalar();
    try {
      size_t used = 0;
      value = std::stoll(text, &used);
      if (used != text.size()) throw std::invalid_argument(text);
    } catch (const std::exception&) {
      Fail(key, "expected an integer, got '" + text + "'");
    }
    if (value < -2147483647LL || value > 2147483647LL) {
      Fail(key, "integer out of range: '" + text + "'");
    }
  }
  RecordEffective(key, YAML::Node(static_cast<int>(value)));
  return static_cast<int>(value);
}

bool Config::GetBool(const std::string& key, bool fallback) {
  YAML::Node node = Scalar(key, "true or false");
  bool value = fallback;
  if (node.IsDefined() && !node.IsNull()) {
    const std::string text = node.Scalar();
    if (text == "true" || text == "True" || text == "yes" || text == "on") {
      value = true;
    } else if (text == "false" || text == "False" || text == "no" || text == "off") {
      value = false;
    } else {
      Fail(key, "expected true or false, got '" + text + "'");
    }
  }
  RecordEffective(key, YAML::Node(value));
  return value;
}

std::string Config::GetString(const std::string& key, const std::string& fallback) {
  YAML::Node node = Scalar(key, "a string");
  std::string value = fallback;
  if (node.IsDefined() && !node.IsNull()) value = node.Scalar();
  RecordEffective(key, YAML::Node(value));
  return value;
}

std::string Config::GetPath(const std::string& key, const std::string& fallback) {
  YAML::Node node = Scalar(key, "a path");
  std::string value = fallback;
  if (node.IsDefined() && !node.IsNull()) value = node.Scalar();
  if (!value.empty() && !base_dir_.empty() && std::filesystem::path(value).is_relative()) {
    value = (std::filesystem::path(base_dir_) / value).lexically_normal().string();
  }
  if (!value.empty()) value = std::filesystem::absolute(value).lexically_normal().string();
  RecordEffective(key, YAML::Node(value));
  return value;
}

std::vector<std::string> Config::GetPathList(const std::string& key) {
  std::vector<std::string> paths;
  const std::optional<YAML::Node> list = GetList(key);
  YAML::Node effective(YAML::NodeType::Sequence);
  effective.SetStyle(YAML::EmitterStyle::Flow);  // one line: key: [a, b]
  if (!list) {
    RecordEffective(key, effective);
    return paths;
  }
  for (size_t j = 0; j < list->size(); ++j) {
    const YAML::Node item = (*list)[j];
    if (!item.IsScalar() || item.Scalar().empty()) {
      Fail(key, "item " + std::to_string(j + 1) + ": expected a path");
    }
    std::filesystem::path value = item.Scalar();
    if (!base_dir_.empty() && value.is_relative()) value = std::filesystem::path(base_dir_) / value;
    paths.push_back(std::filesystem::absolute(value).lexically_normal().string());
    effective.push_back(paths.back());
  }
  RecordEffective(key, effective);
  return paths;
}

std::optional<std::string> Config::GetScalar(const std::string& key) {
  YAML::Node node = Scalar(key, "a value");
  if (!node.IsDefined() || node.IsNull()) return std::nullopt;
  return node.Scalar();
}

std::optional<YAML::Node> Config::GetList(const std::string& key) {
  used_.insert(key);
  std::optional<YAML::Node> node = Find(key);
  if (!node || node->IsNull()) return std::nullopt;
  if (!node->IsSequence()) Fail(key, "expected a list, e.g. [1, 2]");
  RecordEffective(key, YAML::Clone(*node));
  return *node;
}

std::vector<std::string> Config::SectionKeys(const std::string& key) const {
  std::vector<std::string> keys;
  std::optional<YAML::Node> node = key.empty() ? std::optional<YAML::Node>(root_) : Find(key);
  if (!node || !node->IsMap()) return keys;
  for (const auto& kv : *node) keys.push_back(kv.first.as<std::string>());
  return keys;
}

void Config::CheckAllKeysUsed() const {
  std::vector<std::string> leaves;
  CollectLeaves(root_, "", &leaves);
  for (const std::string& leaf : leaves) {
    if (used_.count(leaf) != 0) continue;
    // A value where a section is read (`--set frontend.map=3`): name its keys.
    const auto inside = used_.lower_bound(leaf + ".");
    if (inside != used_.end() && inside->compare(0, leaf.size() + 1, leaf + ".") == 0) {
      throw ConfigError(source_ + ": key " + leaf + " is a section, not a value: set its keys, e.g. " +
                        *inside);
    }
    // A typo: the read key with the fewest edits, when it is close.
    std::string nearest;
    size_t best = leaf.size() / 3 + 1;
    for (const std::string& known : used_) {
      const size_t d = EditDistance(leaf, known, best);
      if (d < best) {
        best = d;
        nearest = known;
      }
    }
    throw ConfigError(source_ + ": unknown key " + leaf +
                      (nearest.empty() ? std::string() : " (did you mean " + nearest + "?)"));
  }
}

std::string Config::EffectiveYaml() const {
  YAML::Emitter out;
  out << effective_;
  return std::string(out.c_str()) + "\n";
}

}  // namespace wheelslam::common
