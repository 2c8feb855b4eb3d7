// All-or-nothing output (issue 9). A run folder is replaced as a whole or not at all: the files
// are written into a fresh hidden sibling folder (.NAME.wheelslam-new-PID), which Commit() swaps
// with the previous folder by one atomic rename (renameat2 RENAME_EXCHANGE; two directory
// renames where the file system lacks it, the old folder kept until the new one is in place),
// then the previous folder is removed. A failed or killed run leaves the previous result intact:
// killed between the fallback's two renames, the previous folder waits as .NAME.wheelslam-old-PID
// and the next run into the same folder (whatever its outcome) puts it back before anything
// else; other hidden siblings left by a killed run are removed then.
// OutputFile does the same for a single file (posegraph's g2o solution).
#pragma once

#include <fstream>
#include <memory>
#include <string>
#include <vector>

namespace wheelslam::common {

/// The command that wrote an output folder ("run", "ins", "convert", "simulate"): the "command"
/// of its summary.json; for a folder written before summary.json named it, told by the file only
/// that command writes. "" when the folder is none of these.
std::string OutputFolderKind(const std::string& folder);

/// Checks an output path before any work: not empty, not an existing file, FIFO or device. For a
/// folder (`kind` non-empty: the command, e.g. "run") an existing folder must be empty or a
/// previous output of the same command (OutputFolderKind), which will be replaced as a whole;
/// another command's folder is refused. Throws ConfigError naming `option` (e.g. "--output").
void CheckOutputPath(const std::string& path, const std::string& option, const std::string& kind);

/// Test hook for kill tests: when the environment variable WHEELSLAM_TEST_KILL_AT is N, the
/// process kills itself (SIGKILL) at the N-th call (1-based). With WHEELSLAM_TEST_KILL_POINTS set,
/// each call prints its number and label on stderr. With WHEELSLAM_TEST_NO_RENAME_EXCHANGE set,
/// OutputSet::Commit takes its fallback (as where renameat2 RENAME_EXCHANGE is unavailable). No
/// effect otherwise.
void KillPoint(const char* label);

class OutputSet {
 public:
  /// Puts back a previous folder a killed run had moved aside and removes other leftovers of
  /// killed runs into `dir`, checks it (CheckOutputPath with `kind`, the command writing; its
  /// summary.json must name it) and creates the hidden sibling folder the files go to (its
  /// parent folder is created if needed).
  OutputSet(std::string dir, std::string kind, std::string option = "--output");
  ~OutputSet();
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;

  /// A stream to the file `name` in the new folder: a plain file name, or FOLDER/NAME (the
  /// folder is made within the new one).
  std::ostream& Open(const std::string& name);
  /// Writes `content` to `name`.
  void Write(const std::string& name, const std::string& content);
  /// Flushes and checks every file, then swaps the new folder in. Throws std::runtime_error if a
  /// write or the swap failed (the previous folder is untouched then).
  void Commit();

  const std::string& dir() const { return dir_; }

 private:
  void Discard();

  std::string dir_;      ///< the final folder
  std::string staging_;  ///< the hidden sibling written to
  std::string kind_;
  std::string option_;
  std::vector<std::string> created_parents_;  ///< folders made above dir_, removed on failure
  bool committed_ = false;
  std::vector<std::pair<std::string, std::unique_ptr<std::ofstream>>> files_;
};

class OutputFile {
 public:
  /// Checks `path` (not empty, not a folder or FIFO), removes leftovers of killed runs, opens a
  /// hidden sibling temporary file (the parent folder is created if needed).
  OutputFile(std::string path, std::string option = "--output");
  ~OutputFile();
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  std::ostream& stream() { return *stream_; }
  /// Flushes, checks and renames the temporary file over `path`.
  void Commit();

 private:
  std::string path_;
  std::string temp_;
  std::vector<std::string> created_parents_;  ///< folders made above path_, removed on failure
  bool committed_ = false;
  std::unique_ptr<std::ofstream> stream_;
};

}  // namespace wheelslam::common
