#include "common/trajectory_io.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "common/angles.h"

namespace wheelslam::common {

std::string ShortestText(double value) {
  char buffer[40];
  for (int precision = 6; precision <= 17; ++precision) {
    std::snprintf(buffer, sizeof buffer, "%.*g", precision, value);
    if (std::strtod(buffer, nullptr) == value) break;
  }
  return buffer;
}

std::string Format(const char* fmt, ...) {
  char buffer[512];
  va_list args;
  va_start(args, fmt);
  const int n = std::vsnprintf(buffer, sizeof buffer, fmt, args);
  va_end(args);
  if (n >= 0 && static_cast<size_t>(n) < sizeof buffer) return std::string(buffer, n);
  std::string big(static_cast<size_t>(n) + 1, '\0');
  va_start(args, fmt);
  std::vsnprintf(big.data(), big.size(), fmt, args);
  va_end(args);
  big.resize(n);
  return big;
}

char* TextWriter::FixedChars(char* out, double value, int precision) {
  // Fast path: the value scaled to an integer of at most 2^53 prints exactly as that integer with
  // the point put in (rounded half away from zero, like printf up to ties of the last digit).
  static constexpr double kPowers[] = {1e0, 1e1, 1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                       1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15};
  if (precision >= 0 && precision <= 15 && std::isfinite(value)) {
    const double scaled = std::abs(value) * kPowers[precision];
    if (scaled < 9.0e15) {
      uint64_t units = static_cast<uint64_t>(scaled + 0.5);
      // Digits two at a time from a table (this runs for every number of every output row),
      // right to left into a scratch, then copied.
      static constexpr char kPairs[] =
          "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
          "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
          "8081828384858687888990919293949596979899";
      char buffer[40];
      char* end = buffer + sizeof buffer;
      char* p = end;
      int k = 0;
      for (; k + 2 <= precision; k += 2) {
        const unsigned pair = static_cast<unsigned>(units % 100);
        units /= 100;
        p -= 2;
        p[0] = kPairs[2 * pair];
        p[1] = kPairs[2 * pair + 1];
      }
      if (k < precision) {
        *--p = static_cast<char>('0' + units % 10);
        units /= 10;
      }
      if (precision > 0) *--p = '.';
      while (units >= 10) {
        const unsigned pair = static_cast<unsigned>(units % 100);
        units /= 100;
        p -= 2;
        p[0] = kPairs[2 * pair];
        p[1] = kPairs[2 * pair + 1];
      }
      // The leading digit; a lone 0 when the integer part is 0 (checked before reading *p).
      if (units > 0 || p == end || *p == '.') *--p = static_cast<char>('0' + units);
      if (std::signbit(value) && scaled + 0.5 >= 1.0) *--p = '-';
      std::memcpy(out, p, static_cast<size_t>(end - p));
      return out + (end - p);
    }
  }
  const auto result = std::to_chars(out, out + kMaxNumberChars, value, std::chars_format::fixed,
                                    precision);
  if (result.ec == std::errc()) return result.ptr;
  // Beyond what fits (a precision above 15 on a huge value): printf, cut to the room there is.
  const int n = std::snprintf(out, kMaxNumberChars, "%.*f", precision, value);
  return out + std::min<size_t>(n > 0 ? static_cast<size_t>(n) : 0, kMaxNumberChars - 1);
}

void AppendFixed(std::string* out, double value, int precision) {
  char buffer[TextWriter::kMaxNumberChars];
  out->append(buffer, TextWriter::FixedChars(buffer, value, precision));
}

TextWriter::TextWriter(std::ostream& out) : out_(out), buffer_(new char[kCapacity]) {}

TextWriter::~TextWriter() { Flush(); }

void TextWriter::Flush() {
  if (size_ > 0) out_.write(buffer_.get(), static_cast<std::streamsize>(size_));
  size_ = 0;
}

void TextWriter::Text(std::string_view text) {
  if (text.size() > kCapacity) {
    Flush();
    out_.write(text.data(), static_cast<std::streamsize>(text.size()));
    return;
  }
  Room(text.size());
  std::memcpy(buffer_.get() + size_, text.data(), text.size());
  size_ += text.size();
}

void TextWriter::Int(long long value) {
  Room(24);
  size_ = static_cast<size_t>(
      std::to_chars(buffer_.get() + size_, buffer_.get() + size_ + 24, value).ptr - buffer_.get());
}

void AppendGeneral(std::string* out, double value, int precision) {
  char buffer[64];
  const auto result =
      precision > 0
          ? std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::general,
                          precision)
          : std::to_chars(buffer, buffer + sizeof buffer, value);
  out->append(buffer, result.ptr);
}

double TumYawFromHeading(double heading_rad) { return WrapAngle(0.5 * kPi - heading_rad); }

void WriteTum(std::ostream& out, const Trajectory& trajectory) {
  TextWriter text(out);
  text.Text("# time x(east) y(north) z(up) qx qy qz qw; ENU: yaw about z counter-clockwise from "
            "east = pi/2 - heading\n");
  for (size_t i = 0; i < trajectory.size(); ++i) {
    const Pose2& p = trajectory.poses[i];
    text.Fixed(trajectory.times[i], 6);
    text.Char(' ');
    text.Fixed(p.east, 9);
    text.Char(' ');
    text.Fixed(p.north, 9);
    text.Text(" 0 0 0 ");
    // Rotation by the ENU yaw about z: q = (0, 0, sin(yaw/2), cos(yaw/2)), yaw in [-pi, pi].
    const double yaw = TumYawFromHeading(p.heading);
    text.Fixed(std::sin(0.5 * yaw), 12);
    text.Char(' ');
    text.Fixed(std::cos(0.5 * yaw), 12);
    text.Char('\n');
  }
}

}  // namespace wheelslam::common
