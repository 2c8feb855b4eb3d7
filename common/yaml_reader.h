// The one YAML reader of wheelslam (config files, --set values, scenario files): a strict subset
// of YAML read from yaml-cpp's event stream into fresh nodes, so hostile text cannot hurt:
// anchors and aliases are rejected (no self-references, no "billion laughs"), exactly one
// document, mapping keys are plain non-empty scalars without '.', unique within their mapping,
// nesting depth and node count are bounded. Every rejection is a ConfigError naming the source
// and the 1-based line.
#pragma once

#include <cstddef>
#include <string>

#include <yaml-cpp/yaml.h>

namespace wheelslam::common {

struct YamlLimits {
  int max_depth = 64;               ///< nested mappings/sequences
  size_t max_nodes = 2'000'000;     ///< scalars + collections in the document
  size_t max_bytes = 64u << 20;     ///< size of the text
};

/// Parses `text` (one YAML document, or nothing: a Null node). `source` names it in errors
/// ("SOURCE: line N: ..."). Throws ConfigError.
YAML::Node ReadYaml(const std::string& text, const std::string& source,
                    const YamlLimits& limits = YamlLimits());

}  // namespace wheelslam::common
