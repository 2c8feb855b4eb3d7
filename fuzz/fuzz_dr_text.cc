// libFuzzer target: the text DR reader (.csv: comma, semicolon or whitespace separated, header).
#include "fuzz/fuzz_dr.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  wheelslam::fuzz::ReadDrBytes(data, size, ".csv");
  return 0;
}
