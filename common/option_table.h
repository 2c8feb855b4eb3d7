// One table per module for its config keys: each key is one row (dotted path, the member it sets,
// the unit a user types and its conversion, the valid range, the doc line); the default is the
// member's in-class default. From the table come the reader (through common::Config's recording
// getters, so the effective config and the unknown-key check follow), the range check and the
// README's key table. The tables live beside the readers (pipeline/, apps/), the options structs
// stay plain (frontend/ knows nothing of YAML). As Ceres's OPTION_GE lines and Cartographer's
// schemas: an option is declared once.
//
//   common::OptionTable<Options> t(common::KeyEqualsValueMessage);
//   t.Real("map.cell_size_m", WHEELSLAM_MEMBER(Options, cell_size_m), common::Plain("m"),
//          common::Range("> 0"), "grid cell size");
//   t.Read(config, &options);  // every row, in table order
//   t.Markdown();              // | key | unit | range | default | meaning |
// pipeline/frontend_config.cc is the example to follow.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/angles.h"
#include "common/config.h"

/// The accessor of a member of `Type` for a table row: WHEELSLAM_MEMBER(PipelineOptions,
/// frontend.loop.window) is a function returning a reference to o.frontend.loop.window.
#define WHEELSLAM_MEMBER(Type, member) \
  [](Type & o) -> auto& { return o.member; }

namespace wheelslam::common {

/// The unit a user types for a key and its conversion to the member's unit, done once at load.
/// The conversion functions are exactly the expressions the member's default is written with
/// (DegToRad(0.05) for 0.05 deg), so a default typed in the file gives the same bits.
struct Unit {
  const char* name = "";                  ///< as typed ("deg", "deg/100 m"); "" for none
  double (*to_member)(double) = nullptr;  ///< nullptr: the member holds the value as typed
  double (*from_member)(double) = nullptr;

  double ToMember(double typed) const { return to_member ? to_member(typed) : typed; }
  /// The member's value as a user types it; converted values are rounded to 12 significant
  /// digits (RadToDeg(DegToRad(0.05)) is 0.049999999999999996), so defaults read as written.
  double FromMember(double value) const;
};

/// A value stored as typed, with a unit only for the README ("m", "s").
constexpr Unit Plain(const char* name) { return Unit{name, nullptr, nullptr}; }
inline constexpr Unit kAsTyped{};
/// Degrees typed, radians held.
inline constexpr Unit kDegrees{"deg", [](double deg) { return DegToRad(deg); },
                               [](double rad) { return RadToDeg(rad); }};

/// The valid values of a number as a user types it, written as in the docs: "[0, 1)", "(0, 10]",
/// "[1, 2^30]", ">= 0", "> 0", "<= 5", "< 1"; "" is any finite number. `note` follows the rule
/// in messages and in the README ("0: no limit"); `tail` follows it in messages only (" or
/// auto"). The text is kept as written for messages and the README.
class Range {
 public:
  Range() = default;
  /// Throws std::logic_error for a malformed spec (a table is built in every test).
  explicit Range(std::string spec, std::string note = "", std::string tail = "");
  /// A rule that depends on another key ("[0, window)"): shown in the README, checked by hand
  /// next to the table.
  static Range CheckedByHand(std::string text);

  /// Finite and inside.
  bool Contains(double value) const;
  /// "must be in [0, 1)", "must be >= 1", then " (note)" and the tail.
  std::string MustBe() const;
  /// The spec and " (note)", for the README.
  std::string Described() const;
  /// "[0, 1)", ">= 1" with the bounds printed by `number` (e.g. 1e6 as 1000000).
  std::string Interval(std::string (*number)(double)) const;

  const std::string& spec() const { return spec_; }
  const std::string& note() const { return note_; }
  double lo() const { return lo_; }
  double hi() const { return hi_; }
  bool lo_open() const { return lo_open_; }
  bool hi_open() const { return hi_open_; }
  bool by_hand() const { return by_hand_; }

 private:
  std::string spec_;
  std::string note_;
  std::string tail_;
  double lo_ = -std::numeric_limits<double>::infinity();
  double hi_ = std::numeric_limits<double>::infinity();
  bool lo_open_ = true;
  bool hi_open_ = true;
  bool by_hand_ = false;
};

/// How a module words a value outside its range: the whole message after "SOURCE: ".
using RangeMessage = std::string (*)(const std::string& key, double value, const Range& range);
/// "key K = V: must be in [0, 1)" (V with 10 significant digits).
std::string KeyEqualsValueMessage(const std::string& key, double value, const Range& range);
/// Up to 10 significant digits, as an ostream with precision(10) prints it.
std::string Text10(double value);
/// The shortest text of a default for the README (0.05, 30, 1e-06).
std::string DefaultText(double value);

/// One choice of a key that takes a name: the name, the enum value, an optional hint that error
/// messages give after the name ("rows must be 0.5 m apart").
struct Choice {
  const char* name;
  int value;
  const char* hint = "";
};

/// One key: what the README shows and how it is read.
template <class Options>
struct OptionRow {
  std::string path;
  std::string unit;
  std::string range;  ///< as the README shows it: "(0, 1]", "reference, paper", "3 numbers"
  std::string doc;
  /// Reads the key from `config` into `options` (type, range, unit), recording it.
  std::function<void(Config& config, Options& options)> read;
  /// The default as a user types it, from a default-constructed Options.
  std::function<std::string()> default_text;
  /// Numbers only (tests probe a module's Validate with it): the typed value into the member.
  std::function<void(Options& options, double typed)> set_typed;
  Range numeric_range;
  /// An optional section (input.origin): absent unless given, so not in the defaults file.
  bool optional = false;
  bool integer = false;  ///< an Integer row (tests step its bounds by 1)
};

/// Three finite numbers [x, y, z] at `path`; absent: `fallback`, recorded as the effective value.
Eigen::Vector3d ReadVector3(Config& config, const std::string& path,
                            const Eigen::Vector3d& fallback);

template <class T>
struct Identity {
  using type = T;
};

/// The keys of one module, in reading order (the order of config_effective.yaml).
template <class Options>
class OptionTable {
 public:
  template <class T>
  using Member = typename Identity<T& (*)(Options&)>::type;

  explicit OptionTable(RangeMessage range_message) : range_message_(range_message) {}

  /// A number; typed in `unit`, held in the member's unit.
  OptionTable& Real(const std::string& path, Member<double> member, Unit unit, Range range,
                    const std::string& doc) {
    OptionRow<Options> row = Row(path, unit.name, range.Described(), doc);
    const RangeMessage message = range_message_;
    row.read = [path, member, unit, range, message](Config& config, Options& o) {
      const bool given = config.Has(path);
      const double typed = config.GetDouble(path, unit.FromMember(member(o)));
      CheckRange(config, path, typed, range, message);
      if (given) member(o) = unit.ToMember(typed);
    };
    row.default_text = [member, unit] {
      Options defaults;
      return DefaultText(unit.FromMember(member(defaults)));
    };
    row.set_typed = [member, unit](Options& o, double typed) { member(o) = unit.ToMember(typed); };
    row.numeric_range = range;
    return Add(std::move(row));
  }

  /// An integer (int, or a seed held as uint64_t / int64_t), read as an int.
  template <class T = int>
  OptionTable& Integer(const std::string& path, Member<T> member, Range range,
                       const std::string& doc, const char* unit = "") {
    OptionRow<Options> row = Row(path, unit, range.Described(), doc);
    const RangeMessage message = range_message_;
    row.read = [path, member, range, message](Config& config, Options& o) {
      const int value = config.GetInt(path, static_cast<int>(member(o)));
      CheckRange(config, path, value, range, message);
      member(o) = static_cast<T>(value);
    };
    row.default_text = [member] {
      Options defaults;
      return std::to_string(static_cast<long long>(member(defaults)));
    };
    row.set_typed = [member](Options& o, double typed) { member(o) = static_cast<T>(typed); };
    row.numeric_range = range;
    row.integer = true;
    return Add(std::move(row));
  }

  OptionTable& Bool(const std::string& path, Member<bool> member, const std::string& doc) {
    OptionRow<Options> row = Row(path, "", "true, false", doc);
    row.read = [path, member](Config& config, Options& o) {
      member(o) = config.GetBool(path, member(o));
    };
    row.default_text = [member] {
      Options defaults;
      return std::string(member(defaults) ? "true" : "false");
    };
    return Add(std::move(row));
  }

  /// Free text (a column name, a format word checked by the module).
  OptionTable& Text(const std::string& path, Member<std::string> member, const std::string& doc,
                    const std::string& range = "") {
    OptionRow<Options> row = Row(path, "", range, doc);
    row.read = [path, member](Config& config, Options& o) {
      member(o) = config.GetString(path, member(o));
    };
    row.default_text = [member] {
      Options defaults;
      return Quoted(member(defaults));
    };
    return Add(std::move(row));
  }

  /// A file path: relative to the config file's folder, absolute after loading; "" stays "".
  OptionTable& Path(const std::string& path, Member<std::string> member, const std::string& doc) {
    OptionRow<Options> row = Row(path, "path", "", doc);
    row.read = [path, member](Config& config, Options& o) {
      member(o) = config.GetPath(path, member(o));
    };
    row.default_text = [member] {
      Options defaults;
      return Quoted(member(defaults));
    };
    return Add(std::move(row));
  }

  /// A name out of `choices` (an enum); anything else is "expected 'a' or 'b', got 'c'".
  template <class Enum>
  OptionTable& Names(const std::string& path, Member<Enum> member, std::vector<Choice> choices,
                     const std::string& doc) {
    std::string names;
    for (size_t i = 0; i < choices.size(); ++i)
      names += (i ? ", " : "") + std::string(choices[i].name);
    OptionRow<Options> row = Row(path, "", names, doc);
    row.read = [path, member, choices](Config& config, Options& o) {
      const std::string name = config.GetString(path, NameOf(choices, static_cast<int>(member(o))));
      for (const Choice& choice : choices) {
        if (name == choice.name) {
          member(o) = static_cast<Enum>(choice.value);
          return;
        }
      }
      config.Fail(path, "expected " + ChoiceList(choices) + ", got '" + name + "'");
    };
    row.default_text = [member, choices] {
      Options defaults;
      return "`" + NameOf(choices, static_cast<int>(member(defaults))) + "`";
    };
    return Add(std::move(row));
  }

  /// A number or one word (`auto`, `none`, `file`). The word sets `flag` when there is one (the
  /// number member keeps its default), else the number member to NaN. Effective values are
  /// recorded as the word or the number.
  OptionTable& NumberOrWord(const std::string& path, Member<double> member, Unit unit,
                            const std::string& word, Member<bool> flag, Range range,
                            const std::string& doc);

  /// Three numbers, e.g. a lever arm [x, y, z] (the module checks their size).
  OptionTable& Vector3(const std::string& path, Member<Eigen::Vector3d> member, const char* unit,
                       const std::string& range, const std::string& doc);

  /// A key the table cannot express (a word or a list, a section shared with another module):
  /// read by `read`; the README shows `default_text`.
  OptionTable& Custom(const std::string& path, std::function<void(Config&, Options&)> read,
                      const std::string& default_text, const std::string& unit,
                      const std::string& range, const std::string& doc) {
    OptionRow<Options> row = Row(path, unit, range, doc);
    row.read = std::move(read);
    row.default_text = [default_text] { return default_text; };
    return Add(std::move(row));
  }

  /// An optional section read by `read` (absent unless given; e.g. a geo origin).
  OptionTable& Section(const std::string& path, std::function<void(Config&, Options&)> read,
                       const std::string& unit, const std::string& doc) {
    Custom(path, std::move(read), "absent", unit, "", doc);
    rows_.back().optional = true;
    return *this;
  }

  /// Reads every row into `options` (whose values are the defaults of absent keys).
  void Read(Config& config, Options* options) const {
    for (const OptionRow<Options>& row : rows_) row.read(config, *options);
  }

  /// The README's key table: | key | unit | range | default | meaning |.
  std::string Markdown() const;

  const std::vector<OptionRow<Options>>& rows() const { return rows_; }

 private:
  static OptionRow<Options> Row(const std::string& path, const std::string& unit,
                                const std::string& range, const std::string& doc) {
    OptionRow<Options> row;
    row.path = path;
    row.unit = unit;
    row.range = range;
    row.doc = doc;
    return row;
  }
  OptionTable& Add(OptionRow<Options> row) {
    rows_.push_back(std::move(row));
    return *this;
  }
  static void CheckRange(const Config& config, const std::string& path, double value,
                         const Range& range, RangeMessage message);
  static std::string Quoted(const std::string& text) {
    return text.empty() ? std::string("\"\"") : "`" + text + "`";
  }
  static std::string NameOf(const std::vector<Choice>& choices, int value);
  static std::string ChoiceList(const std::vector<Choice>& choices);

  RangeMessage range_message_;
  std::vector<OptionRow<Options>> rows_;
};

// Non-template parts (option_table.cc).
namespace option_table_detail {
void CheckRange(const Config& config, const std::string& path, double value, const Range& range,
                RangeMessage message);
std::string NameOf(const std::vector<Choice>& choices, int value);
std::string ChoiceList(const std::vector<Choice>& choices);
/// Reads a number-or-word key: nullopt for the word, else the number (typed); records it.
std::optional<double> ReadNumberOrWord(Config& config, const std::string& path,
                                       const std::string& word, bool default_is_word,
                                       double default_typed, const Range& range,
                                       RangeMessage message);
std::string Markdown(const std::vector<std::vector<std::string>>& rows);
}  // namespace option_table_detail

template <class Options>
void OptionTable<Options>::CheckRange(const Config& config, const std::string& path, double value,
                                      const Range& range, RangeMessage message) {
  option_table_detail::CheckRange(config, path, value, range, message);
}

template <class Options>
std::string OptionTable<Options>::NameOf(const std::vector<Choice>& choices, int value) {
  return option_table_detail::NameOf(choices, value);
}

template <class Options>
std::string OptionTable<Options>::ChoiceList(const std::vector<Choice>& choices) {
  return option_table_detail::ChoiceList(choices);
}

template <class Options>
OptionTable<Options>& OptionTable<Options>::NumberOrWord(const std::string& path,
                                                         Member<double> member, Unit unit,
                                                         const std::string& word, Member<bool> flag,
                                                         Range range, const std::string& doc) {
  OptionRow<Options> row =
      Row(path, unit.name,
          (range.spec().empty() ? std::string("number") : range.Described()) + " or `" + word + "`",
          doc);
  const RangeMessage message = range_message_;
  const auto default_is_word = [member, flag](Options& o) {
    return flag ? flag(o) : std::isnan(member(o));
  };
  row.read = [path, member, unit, word, flag, range, message, default_is_word](Config& config,
                                                                               Options& o) {
    const bool given = config.Has(path);
    const bool word_default = default_is_word(o);
    const std::optional<double> typed = option_table_detail::ReadNumberOrWord(
        config, path, word, word_default, word_default ? 0.0 : unit.FromMember(member(o)), range,
        message);
    if (!given) return;  // the default, recorded
    if (flag) flag(o) = !typed.has_value();
    if (typed) {
      member(o) = unit.ToMember(*typed);
    } else if (!flag) {
      member(o) = std::numeric_limits<double>::quiet_NaN();
    }
  };
  row.default_text = [member, unit, word, default_is_word] {
    Options defaults;
    return default_is_word(defaults) ? "`" + word + "`"
                                     : DefaultText(unit.FromMember(member(defaults)));
  };
  return Add(std::move(row));
}

template <class Options>
OptionTable<Options>& OptionTable<Options>::Vector3(const std::string& path,
                                                    Member<Eigen::Vector3d> member,
                                                    const char* unit, const std::string& range,
                                                    const std::string& doc) {
  OptionRow<Options> row = Row(path, unit, range, doc);
  row.read = [path, member](Config& config, Options& o) {
    member(o) = ReadVector3(config, path, member(o));
  };
  row.default_text = [member] {
    Options defaults;
    const Eigen::Vector3d& v = member(defaults);
    return "[" + DefaultText(v.x()) + ", " + DefaultText(v.y()) + ", " + DefaultText(v.z()) + "]";
  };
  return Add(std::move(row));
}

template <class Options>
std::string OptionTable<Options>::Markdown() const {
  std::vector<std::vector<std::string>> cells;
  for (const OptionRow<Options>& row : rows_) {
    cells.push_back({"`" + row.path + "`", row.unit, row.range, row.default_text(), row.doc});
  }
  return option_table_detail::Markdown(cells);
}

}  // namespace wheelslam::common
