// Shared by the two DR reader targets: the input goes through a file (ReadDrFile is the API the
// program uses; it tells the format from the content, so the two targets reach both readers),
// in /dev/shm when it exists.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

#include "common/dr_io.h"
#include "common/error.h"

namespace wheelslam::fuzz {

inline void ReadDrBytes(const uint8_t* data, size_t size, const char* extension) {
  static const std::string path =
      (std::filesystem::exists("/dev/shm") ? std::string("/dev/shm") : std::filesystem::temp_directory_path().string()) +
      "/wheelslam_fuzz_" + std::to_string(::getpid()) + extension;
  FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return;
  if (size > 0) std::fwrite(data, 1, size, f);
  std::fclose(f);
  try {
    const common::DrSequence seq = common::ReadDrFile(path);
    // What the reader accepts is valid by its own rules.
    common::ValidateDrRows(seq.rows, path);
    if (seq.rows.size() < 2) __builtin_trap();
  } catch (const common::DataError&) {
  } catch (const common::ConfigError&) {
  }
}

}  // namespace wheelslam::fuzz
