// libFuzzer target: the binary DR reader (little-endian float64 x 4 per row) and its validation.
#include "fuzz/fuzz_dr.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  wheelslam::fuzz::ReadDrBytes(data, size, ".bin");
  return 0;
}
