// All-or-nothing output: files are written under temporary names in the output folder and renamed
// to their final names only by Commit(), so a run that fails leaves nothing half-written.
#pragma once

#include <fstream>
#include <memory>
#include <string>
#include <vector>

namespace wheelslam::common {

class OutputSet {
 public:
  /// Creates `dir` if needed (removed again on failure if it was created here and left empty).
  explicit OutputSet(std::string dir);
  ~OutputSet();
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;

  /// A stream to the temporary file behind `name` (a plain file name inside dir).
  std::ostream& Open(const std::string& name);
  /// Writes `content` to `name` (through a temporary file as above).
  void Write(const std::string& name, const std::string& content);
  /// Flushes, checks and renames every file to its final name. Throws std::runtime_error if any
  /// write failed (nothing is renamed then).
  void Commit();

  const std::string& dir() const { return dir_; }
  std::string PathOf(const std::string& name) const;

 private:
  struct Pending {
    std::string final_path;
    std::string temp_path;
    std::unique_ptr<std::ofstream> stream;
  };
  void Discard();

  std::string dir_;
  bool created_dir_ = false;
  bool committed_ = false;
  std::vector<Pending> pending_;
};

}  // namespace wheelslam::common
