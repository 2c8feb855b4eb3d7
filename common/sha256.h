// SHA-256 (FIPS 180-4) of bytes and files, for the provenance in summary.json (the input's
// checksum). Written out here rather than pulling in a crypto library for one digest.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace wheelslam::common {

class Sha256 {
 public:
  Sha256();
  void Update(const void* data, size_t size);
  /// The digest as 64 lowercase hex digits; the object is spent after it.
  std::string HexDigest();

 private:
  void Block(const uint8_t* block);
  std::array<uint32_t, 8> state_;
  std::array<uint8_t, 64> buffer_{};
  size_t buffered_ = 0;
  uint64_t length_ = 0;  // bytes
};

std::string Sha256Hex(const std::string& data);
/// The file's digest; throws DataError naming the file when it cannot be read.
std::string Sha256File(const std::string& path);

}  // namespace wheelslam::common
