// SHA-256 against the FIPS 180-4 / NIST example vectors, across block boundaries, and of files.
#include "common/sha256.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "common/error.h"

namespace wheelslam::common {
namespace {

TEST(Sha256Test, NistVectors) {
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(Sha256Hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256Test, PiecewiseEqualsWhole) {
  std::string data;
  for (int i = 0; i < 1000; ++i) data += static_cast<char>(i * 37 + 11);
  const std::string whole = Sha256Hex(data);
  for (size_t piece : {1u, 3u, 55u, 56u, 63u, 64u, 65u, 200u}) {
    Sha256 h;
    for (size_t at = 0; at < data.size(); at += piece) {
      h.Update(data.data() + at, std::min(piece, data.size() - at));
    }
    EXPECT_EQ(h.HexDigest(), whole) << piece;
  }
}

TEST(Sha256Test, Files) {
  const auto path = std::filesystem::temp_directory_path() / "wheelslam_sha256_test.bin";
  std::ofstream(path, std::ios::binary) << std::string(70000, 'x') << "end";
  EXPECT_EQ(Sha256File(path.string()), Sha256Hex(std::string(70000, 'x') + "end"));
  std::filesystem::remove(path);
  EXPECT_THROW(Sha256File(path.string()), DataError);
}

}  // namespace
}  // namespace wheelslam::common
