// Trajectory output in the TUM format (time x y z qx qy qz qw) in ENU, as evo and ROS tools expect:
// x = east, y = north, z = 0 (up), q = rotation about z by the yaw counter-clockwise from east
// (yaw = pi/2 - heading; headings elsewhere are from north towards east), and text helpers.
#pragma once

#include <cstddef>
#include <memory>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include "common/pose2.h"

namespace wheelslam::common {

struct Trajectory {
  std::vector<double> times;
  std::vector<Pose2> poses;
  size_t size() const { return poses.size(); }
};

/// One pose per line: time (6 decimals), x = east, y = north (9 decimals), 0, then the ENU yaw's
/// quaternion 0 0 sin(yaw/2) cos(yaw/2) (12 decimals).
void WriteTum(std::ostream& out, const Trajectory& trajectory);

/// The TUM/ENU yaw (counter-clockwise from east) of a heading (clockwise from north), in
/// [-pi, pi]; its own inverse.
double TumYawFromHeading(double heading_rad);

/// Appends `value` with `precision` digits after the point (std::to_chars: exact and fast).
void AppendFixed(std::string* out, double value, int precision);
/// Appends `value` in the shortest form that reads back as the same double, or with `precision`
/// significant digits when given (> 0).
void AppendGeneral(std::string* out, double value, int precision = 0);

/// Text for a stream, built in one 64 KiB buffer that goes out as it fills (a whole-file string
/// would be faulted in page by page only to be copied once). Fixed() prints like AppendFixed.
/// The destructor writes the rest; errors show in the stream's state.
class TextWriter {
 public:
  explicit TextWriter(std::ostream& out);
  ~TextWriter();
  TextWriter(const TextWriter&) = delete;
  TextWriter& operator=(const TextWriter&) = delete;

  void Fixed(double value, int precision) {
    Room(kMaxNumberChars);
    size_ = static_cast<size_t>(FixedChars(buffer_.get() + size_, value, precision) - buffer_.get());
  }
  void Char(char c) {
    Room(1);
    buffer_[size_++] = c;
  }
  void Text(std::string_view text);
  void Int(long long value);
  /// ",north,east,heading" as the named CSV columns have them (9, 9 and 12 decimals).
  void PoseColumns(const Pose2& pose) {
    Char(',');
    Fixed(pose.north, 9);
    Char(',');
    Fixed(pose.east, 9);
    Char(',');
    Fixed(pose.heading, 12);
  }
  void Flush();

  /// The most characters Fixed() writes for one number.
  static constexpr size_t kMaxNumberChars = 400;
  /// Writes `value` as AppendFixed does at `out`, which must have kMaxNumberChars of room;
  /// returns the end.
  static char* FixedChars(char* out, double value, int precision);

 private:
  void Room(size_t n) {
    if (size_ + n > kCapacity) Flush();
  }
  static constexpr size_t kCapacity = size_t{1} << 16;
  std::ostream& out_;
  std::unique_ptr<char[]> buffer_;
  size_t size_ = 0;
};

/// printf-style formatting into a std::string (for the writers' fixed-precision columns).
std::string Format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));

/// The shortest %g text of `value` that reads back to the same double ("37.5", "0.1").
std::string ShortestText(double value);

}  // namespace wheelslam::common
