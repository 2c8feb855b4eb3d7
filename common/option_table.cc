#include "common/option_table.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

#include "common/error.h"
#include "common/trajectory_io.h"

namespace wheelslam::common {
namespace {

double ParseBound(const std::string& text, const std::string& spec) {
  size_t used = 0;
  double value = 0.0;
  try {
    value = std::stod(text, &used);
    // A power as the docs write it: 2^30.
    if (used < text.size() && text[used] == '^') {
      size_t exponent_used = 0;
      const int exponent = std::stoi(text.substr(used + 1), &exponent_used);
      value = std::pow(value, exponent);
      used += 1 + exponent_used;
    }
  } catch (const std::exception&) {
    used = 0;
  }
  while (used < text.size() && text[used] == ' ') ++used;
  if (used == 0 || used != text.size()) throw std::logic_error("malformed range '" + spec + "'");
  return value;
}

std::string Shortest(double value) { return ShortestText(value); }

bool TwoSided(const std::string& spec) { return spec[0] == '[' || spec[0] == '('; }

}  // namespace

double Unit::FromMember(double value) const {
  if (from_member == nullptr) return value;
  const double typed = from_member(value);
  if (!std::isfinite(typed)) return typed;
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.12g", typed);
  return std::strtod(buffer, nullptr);
}

Range::Range(std::string spec, std::string note, std::string tail)
    : spec_(std::move(spec)), note_(std::move(note)), tail_(std::move(tail)) {
  if (spec_.empty()) return;
  if (TwoSided(spec_)) {
    const size_t comma = spec_.find(',');
    const char close = spec_.back();
    if (comma == std::string::npos || (close != ']' && close != ')')) {
      throw std::logic_error("malformed range '" + spec_ + "'");
    }
    lo_open_ = spec_[0] == '(';
    hi_open_ = close == ')';
    lo_ = ParseBound(spec_.substr(1, comma - 1), spec_);
    hi_ = ParseBound(spec_.substr(comma + 1, spec_.size() - comma - 2), spec_);
    return;
  }
  const bool equal = spec_.size() > 1 && spec_[1] == '=';
  const std::string bound = spec_.substr(equal ? 3 : 2);
  if (spec_[0] == '>') {
    lo_ = ParseBound(bound, spec_);
    lo_open_ = !equal;
  } else if (spec_[0] == '<') {
    hi_ = ParseBound(bound, spec_);
    hi_open_ = !equal;
  } else {
    throw std::logic_error("malformed range '" + spec_ + "'");
  }
}

Range Range::CheckedByHand(std::string text) {
  Range range;
  range.spec_ = std::move(text);
  range.by_hand_ = true;
  return range;
}

bool Range::Contains(double value) const {
  if (by_hand_) return true;
  if (!std::isfinite(value)) return false;
  return (lo_open_ ? value > lo_ : value >= lo_) && (hi_open_ ? value < hi_ : value <= hi_);
}

std::string Range::MustBe() const {
  std::string text = (TwoSided(spec_) ? "must be in " : "must be ") + spec_;
  if (!note_.empty()) text += " (" + note_ + ")";
  return text + tail_;
}

std::string Range::Described() const { return note_.empty() ? spec_ : spec_ + " (" + note_ + ")"; }

std::string Range::Interval(std::string (*number)(double)) const {
  std::string text;
  if (TwoSided(spec_)) {
    text = std::string(lo_open_ ? "(" : "[") + number(lo_) + ", " + number(hi_) +
           (hi_open_ ? ")" : "]");
  } else {
    const size_t space = spec_.find(' ');
    text = spec_.substr(0, space) + " " + number(std::isinf(lo_) ? hi_ : lo_);
  }
  if (!note_.empty()) text += " (" + note_ + ")";
  return text + tail_;
}

std::string Text10(double value) {
  std::ostringstream out;
  out.precision(10);
  out << value;
  return out.str();
}

std::string DefaultText(double value) { return Shortest(value); }

std::string KeyEqualsValueMessage(const std::string& key, double value, const Range& range) {
  return "key " + key + " = " + Text10(value) + ": " + range.MustBe();
}

Eigen::Vector3d ReadVector3(Config& config, const std::string& path,
                            const Eigen::Vector3d& fallback) {
  const std::optional<YAML::Node> list = config.GetList(path);
  if (!list) {
    YAML::Node effective(YAML::NodeType::Sequence);
    for (int i = 0; i < 3; ++i) effective.push_back(fallback[i]);
    config.RecordEffective(path, effective);
    return fallback;
  }
  if (list->size() != 3) config.Fail(path, "expected 3 numbers, e.g. [0.0, 0.0, 0.02]");
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    try {
      v[i] = (*list)[i].as<double>();
    } catch (const YAML::Exception&) {
      config.Fail(path, "element " + std::to_string(i) + " is not a number");
    }
    if (!std::isfinite(v[i])) config.Fail(path, "element " + std::to_string(i) + " is not finite");
  }
  return v;
}

namespace option_table_detail {

void CheckRange(const Config& config, const std::string& path, double value, const Range& range,
                RangeMessage message) {
  if (range.spec().empty() || range.Contains(value)) return;
  throw ConfigError(config.source() + ": " + message(path, value, range));
}

std::string NameOf(const std::vector<Choice>& choices, int value) {
  for (const Choice& choice : choices) {
    if (choice.value == value) return choice.name;
  }
  throw std::logic_error("an enum value without a name in its option table");
}

std::string ChoiceList(const std::vector<Choice>& choices) {
  std::string text;
  for (size_t i = 0; i < choices.size(); ++i) {
    if (i > 0) text += i + 1 == choices.size() ? " or " : ", ";
    text += "'" + std::string(choices[i].name) + "'";
    if (*choices[i].hint != '\0') text += " (" + std::string(choices[i].hint) + ")";
  }
  return text;
}

std::optional<double> ReadNumberOrWord(Config& config, const std::string& path,
                                       const std::string& word, bool default_is_word,
                                       double default_typed, const Range& range,
                                       RangeMessage message) {
  const std::optional<std::string> text = config.GetScalar(path);
  if (!text || *text == word) {
    const bool is_word = text ? true : default_is_word;
    config.RecordEffective(path, is_word ? YAML::Node(word) : YAML::Node(default_typed));
    return is_word ? std::nullopt : std::optional<double>(default_typed);
  }
  size_t used = 0;
  double value = 0.0;
  try {
    value = std::stod(*text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text->size() || !std::isfinite(value)) {
    config.Fail(path, "expected a number or '" + word + "', got '" + *text + "'");
  }
  CheckRange(config, path, value, range, message);
  config.RecordEffective(path, YAML::Node(value));
  return value;
}

std::string Markdown(const std::vector<std::vector<std::string>>& rows) {
  std::string text = "| key | unit | range | default | meaning |\n|---|---|---|---|---|\n";
  for (const std::vector<std::string>& row : rows) {
    text += "|";
    for (const std::string& cell : row) {
      std::string escaped;
      for (char c : cell) escaped += c == '|' ? std::string("\\|") : std::string(1, c);
      text += escaped.empty() ? " |" : " " + escaped + " |";
    }
    text += "\n";
  }
  return text;
}

}  // namespace option_table_detail
}  // namespace wheelslam::common
