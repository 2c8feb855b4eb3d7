// Where the particle filter's random draws come from: a seeded counter-based generator (default),
// or the reference implementation's own draws replayed from files (frontend-reference.md,
// "Replaying"), for exact comparisons.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace wheelslam::frontend {

class DrawSource {
 public:
  virtual ~DrawSource() = default;
  /// The distance draw z1 and heading draw z2 of `particle` at `row` (row >= 1). Random access:
  /// the best particle's lineage is re-traced from these at the end.
  virtual void MotionNormals(int row, int particle, double* z1, double* z2) const = 0;
  /// The draws of particles begin..end-1 at `row`: out[2p] = z1, out[2p + 1] = z2. Safe to call
  /// from several threads at once for disjoint ranges.
  virtual void RowNormals(int row, int begin, int end, double* out) const {
    for (int p = begin; p < end; ++p) MotionNormals(row, p, &out[2 * p], &out[2 * p + 1]);
  }
  /// The n uniforms U_0..U_{n-1} on [0, 1) of the `resampling`-th resampling (0-based).
  virtual void ResamplingUniforms(int resampling, int n, double* u) const = 0;
};

/// Counter-based: the draws of (row, particle) are a pure function of (seed, row, particle), so
/// the same seed gives the same bits on every platform and any draw can be regenerated.
class SeededDrawSource : public DrawSource {
 public:
  explicit SeededDrawSource(uint64_t seed) : seed_(seed) {}
  void MotionNormals(int row, int particle, double* z1, double* z2) const override;
  void RowNormals(int row, int begin, int end, double* out) const override;
  void ResamplingUniforms(int resampling, int n, double* u) const override;

 private:
  uint64_t seed_;
};

/// The reference's draws: normals consumed row by row, 2 per particle (z1 then z2); uniforms N at
/// a time per resampling. Throws common::DataError when a draw past the end is needed.
class ReplayDrawSource : public DrawSource {
 public:
  /// Reads little-endian float64 files; `particles` fixes the layout of the normals.
  ReplayDrawSource(const std::string& normals_path, const std::string& uniforms_path,
                   int particles);
  ReplayDrawSource(std::vector<double> normals, std::vector<double> uniforms, int particles);
  void MotionNormals(int row, int particle, double* z1, double* z2) const override;
  void RowNormals(int row, int begin, int end, double* out) const override;
  void ResamplingUniforms(int resampling, int n, double* u) const override;
  /// Rows (including row 0) the normals cover.
  size_t RowsCovered() const;

 private:
  std::vector<double> normals_;
  std::vector<double> uniforms_;
  int particles_;
  std::string normals_path_ = "replay normals";
  std::string uniforms_path_ = "replay uniforms";
};

}  // namespace wheelslam::frontend
