#include "frontend/draw_source.h"

#include <cmath>
#include <cstring>
#include <fstream>

#include "common/error.h"
#include "common/random.h"

namespace wheelslam::frontend {
namespace {

constexpr uint64_t kMotionStream = 0x6d6f74696f6eULL;    // "motion"
constexpr uint64_t kResampleStream = 0x726573616d70ULL;  // "resamp"

std::vector<double> ReadFloat64File(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw common::DataError(path + ": cannot open draw file");
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.size() % 8 != 0) {
    throw common::DataError(path + ": size " + std::to_string(bytes.size()) +
                            " bytes is not a multiple of 8 (float64 draws)");
  }
  std::vector<double> values(bytes.size() / 8);
  for (size_t i = 0; i < values.size(); ++i) {
    uint64_t bits = 0;
    for (int b = 7; b >= 0; --b) bits = (bits << 8) | static_cast<unsigned char>(bytes[8 * i + b]);
    std::memcpy(&values[i], &bits, 8);
    if (!std::isfinite(values[i])) {
      throw common::DataError(path + ": draw " + std::to_string(i) + " is not finite");
    }
  }
  return values;
}

}  // namespace

void SeededDrawSource::MotionNormals(int row, int particle, double* z1, double* z2) const {
  common::Rng rng(common::HashCombine(seed_ ^ kMotionStream, static_cast<uint64_t>(row),
                                      static_cast<uint64_t>(particle)));
  rng.NormalPair(z1, z2);
}

void SeededDrawSource::RowNormals(int row, int begin, int end, double* out) const {
  const uint64_t row_seed = seed_ ^ kMotionStream;
  for (int p = begin; p < end; ++p) {
    common::Rng rng(common::HashCombine(row_seed, static_cast<uint64_t>(row),
                                        static_cast<uint64_t>(p)));
    out[2 * p] = rng.Normal();
    out[2 * p + 1] = rng.Normal();
  }
}

void SeededDrawSource::ResamplingUniforms(int resampling, int n, double* u) const {
  common::Rng rng(common::HashCombine(seed_ ^ kResampleStream, static_cast<uint64_t>(resampling)));
  for (int k = 0; k < n; ++k) u[k] = rng.Uniform();
}

ReplayDrawSource::ReplayDrawSource(const std::string& normals_path,
                                   const std::string& uniforms_path, int particles)
    : ReplayDrawSource(ReadFloat64File(normals_path), ReadFloat64File(uniforms_path), particles) {
  normals_path_ = normals_path;
  uniforms_path_ = uniforms_path;
  for (size_t i = 0; i < uniforms_.size(); ++i) {
    if (uniforms_[i] < 0.0 || uniforms_[i] >= 1.0) {
      throw common::DataError(uniforms_path + ": draw " + std::to_string(i) + " = " +
                              std::to_string(uniforms_[i]) + " is not in [0, 1)");
    }
  }
}

ReplayDrawSource::ReplayDrawSource(std::vector<double> normals, std::vector<double> uniforms,
                                   int particles)
    : normals_(std::move(normals)), uniforms_(std::move(uniforms)), particles_(particles) {}

size_t ReplayDrawSource::RowsCovered() const {
  return normals_.size() / (2 * static_cast<size_t>(particles_)) + 1;
}

void ReplayDrawSource::MotionNormals(int row, int particle, double* z1, double* z2) const {
  const size_t index = (static_cast<size_t>(row) - 1) * 2 * particles_ + 2 * particle;
  if (row < 1 || index + 1 >= normals_.size()) {
    throw common::DataError(normals_path_ + ": has " + std::to_string(normals_.size()) +
                            " normal draws; row " + std::to_string(row) + " needs " +
                            std::to_string(index + 2));
  }
  *z1 = normals_[index];
  *z2 = normals_[index + 1];
}

void ReplayDrawSource::RowNormals(int row, int begin, int end, double* out) const {
  if (begin >= end) return;
  const size_t first = ((static_cast<size_t>(row) - 1) * particles_ + begin) * 2;
  const size_t count = 2 * static_cast<size_t>(end - begin);
  if (row < 1 || end > particles_ || first + count > normals_.size()) {
    double z1, z2;
    MotionNormals(row, end - 1, &z1, &z2);  // throws the DataError naming the file
  }
  std::memcpy(out + 2 * begin, normals_.data() + first, sizeof(double) * count);
}

void ReplayDrawSource::ResamplingUniforms(int resampling, int n, double* u) const {
  const size_t begin = static_cast<size_t>(resampling) * n;
  if (begin + n > uniforms_.size()) {
    throw common::DataError(uniforms_path_ + ": has " + std::to_string(uniforms_.size()) +
                            " uniform draws; resampling " + std::to_string(resampling + 1) +
                            " needs " + std::to_string(begin + n));
  }
  std::memcpy(u, uniforms_.data() + begin, sizeof(double) * n);
}

}  // namespace wheelslam::frontend
