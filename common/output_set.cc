#include "common/output_set.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <system_error>
#include <vector>

#include "common/error.h"

namespace wheelslam::common {

namespace fs = std::filesystem;

namespace {

constexpr const char* kTag = ".wheelslam-";

// The absolute, normalised target (a trailing '/' dropped, a symlink resolved); throws for "",
// "/" and the like.
fs::path Target(const std::string& path, const std::string& option) {
  if (path.empty()) throw ConfigError(option + ": empty path");
  std::error_code ec;
  fs::path p = fs::absolute(path, ec).lexically_normal();
  if (ec) throw ConfigError(option + " " + path + ": " + ec.message());
  if (p.filename().empty()) p = p.parent_path();
  if (fs::is_symlink(p, ec)) {
    const fs::path resolved = fs::canonical(p, ec);
    if (!ec) p = resolved;
  }
  if (p.filename().empty() || p == p.root_path()) {
    throw ConfigError(option + " " + path + ": not usable as an output path");
  }
  return p;
}

std::string HiddenSibling(const fs::path& target, const char* kind, long pid) {
  return (target.parent_path() / ("." + target.filename().string() + kTag + kind + "-" +
                                  std::to_string(pid)))
      .string();
}

// The pid of a .NAME.wheelslam-{new,old}-PID sibling whose process is gone (a killed run), or 0.
long DeadPid(const std::string& name, const std::string& prefix, const char* kind) {
  const std::string head = prefix + kind + "-";
  if (name.size() <= head.size() || name.compare(0, head.size(), head) != 0) return 0;
  char* end = nullptr;
  const long pid = std::strtol(name.c_str() + head.size(), &end, 10);
  if (*end != '\0' || pid <= 0) return 0;
  if (pid == static_cast<long>(::getpid())) return 0;
  if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) return 0;  // still running
  return pid;
}

// What killed runs into `target` left. Commit without RENAME_EXCHANGE moves the previous folder
// aside (.NAME.wheelslam-old-PID) before it moves the new one in: killed between the two, NAME is
// missing and the previous result is the old sibling. It is put back first, so no later run
// (however it ends) loses it; then the other leftovers are removed.
void RecoverLeftovers(const fs::path& target) {
  const std::string prefix = "." + target.filename().string() + kTag;
  std::error_code ec;
  std::vector<fs::path> dead;
  for (fs::directory_iterator it(target.parent_path(), ec), end; !ec && it != end;
       it.increment(ec)) {
    const std::string name = it->path().filename().string();
    std::error_code status_ec;
    if (DeadPid(name, prefix, "old") != 0 && !fs::exists(fs::symlink_status(target, status_ec))) {
      if (::rename(it->path().c_str(), target.c_str()) == 0) continue;  // the previous result
    }
    if (DeadPid(name, prefix, "new") != 0 || DeadPid(name, prefix, "old") != 0) {
      dead.push_back(it->path());
    }
  }
  for (const fs::path& p : dead) fs::remove_all(p, ec);
}

// The test hook of the fallback swap: WHEELSLAM_TEST_NO_RENAME_EXCHANGE set makes Commit behave
// as on a file system without renameat2(RENAME_EXCHANGE).
bool ExchangeAvailable() {
  static const bool available = std::getenv("WHEELSLAM_TEST_NO_RENAME_EXCHANGE") == nullptr;
  return available;
}

// Creates the missing folders above `target`; returns them, the deepest first, so that a run
// that fails can remove what it created (RemoveCreated).
std::vector<std::string> CreateParent(const fs::path& target, const std::string& option) {
  std::vector<std::string> missing;
  std::error_code ec;
  for (fs::path p = target.parent_path(); !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
    missing.push_back(p.string());
    if (p == p.parent_path()) break;
  }
  fs::create_directories(target.parent_path(), ec);
  if (ec) {
    throw ConfigError(option + " " + target.string() + ": cannot create " +
                      target.parent_path().string() + ": " + ec.message());
  }
  return missing;
}

// Removes the folders CreateParent made, while they are empty.
void RemoveCreated(const std::vector<std::string>& created) {
  std::error_code ec;
  for (const std::string& p : created) {
    if (!fs::remove(p, ec)) break;  // not empty (or gone): keep it and what is above it
  }
}

}  // namespace

void KillPoint(const char* label) {
  static const long kill_at = [] {
    const char* text = std::getenv("WHEELSLAM_TEST_KILL_AT");
    return text != nullptr ? std::strtol(text, nullptr, 10) : 0L;
  }();
  static const bool print = std::getenv("WHEELSLAM_TEST_KILL_POINTS") != nullptr;
  static long count = 0;
  if (kill_at <= 0 && !print) return;
  ++count;
  if (print) std::fprintf(stderr, "kill point %ld: %s\n", count, label);
  if (count == kill_at) ::kill(::getpid(), SIGKILL);
}

std::string OutputFolderKind(const std::string& folder) {
  const fs::path dir(folder);
  std::error_code ec;
  const fs::path summary = dir / "summary.json";
  if (fs::is_regular_file(summary, ec)) {
    // A top-level line of the 2-space indented JSON the commands write: `  "command": "run",`.
    std::ifstream in(summary, std::ios::binary);
    const std::string key = "  \"command\": \"";
    std::string line;
    for (long n = 0; n < 100000 && std::getline(in, line); ++n) {
      if (line.compare(0, key.size(), key) != 0) continue;
      const size_t end = line.find('"', key.size());
      if (end != std::string::npos) return line.substr(key.size(), end - key.size());
    }
    // Written before summary.json named its command.
    if (fs::is_regular_file(dir / "navigation.csv", ec)) return "ins";
    if (fs::is_regular_file(dir / "trajectories.csv", ec)) return "run";
    return "";
  }
  if (fs::is_regular_file(dir / "scenario_effective.yaml", ec)) return "simulate";
  if (fs::is_regular_file(dir / "drives.csv", ec) &&
      fs::is_regular_file(dir / "drive_1" / "scenario_effective.yaml", ec)) {
    return "simulate";  // simulate --drives N
  }
  if (fs::is_regular_file(dir / "trajectories.csv", ec)) return "run";  // Result.write()
  if (fs::is_regular_file(dir / "dr.bin", ec) && fs::is_regular_file(dir / "config_effective.yaml", ec)) {
    return "convert";
  }
  return "";
}

void CheckOutputPath(const std::string& path, const std::string& option, const std::string& kind) {
  const fs::path target = Target(path, option);
  std::error_code ec;
  const fs::file_status status = fs::status(target, ec);
  if (status.type() == fs::file_type::not_found || ec) return;  // created by the run
  const bool folder = !kind.empty();
  if (!folder) {
    if (fs::is_regular_file(status)) return;
    throw ConfigError(option + " " + path + ": exists and is " +
                      (fs::is_directory(status) ? "a folder" : "not a regular file") +
                      "; expected a file name");
  }
  if (!fs::is_directory(status)) {
    throw ConfigError(option + " " + path + ": exists and is not a folder");
  }
  if (fs::is_empty(target, ec)) return;
  const std::string written_by = OutputFolderKind(target.string());
  if (written_by == kind) return;
  if (written_by.empty()) {
    throw ConfigError(option + " " + path +
                      ": the folder exists and is not a previous output of wheelslam " + kind +
                      (kind == "simulate" ? " (no scenario_effective.yaml)"
                                          : " (no summary.json naming it)") +
                      "; it would be replaced as a whole, so choose a new or empty folder");
  }
  throw ConfigError(option + " " + path + ": the folder holds the output of wheelslam " +
                    written_by + "; wheelslam " + kind +
                    " replaces only a folder it wrote itself, so choose another folder");
}

OutputSet::OutputSet(std::string dir, std::string kind, std::string option) {
  const fs::path target = Target(dir, option);
  RecoverLeftovers(target);
  CheckOutputPath(dir, option, kind);
  dir_ = target.string();
  created_parents_ = CreateParent(target, option);
  staging_ = HiddenSibling(target, "new", ::getpid());
  std::error_code ec;
  fs::remove_all(staging_, ec);
  if (!fs::create_directory(staging_, ec) || ec) {
    RemoveCreated(created_parents_);
    throw ConfigError(option + " " + dir + ": cannot create " + staging_ + ": " +
                      (ec ? ec.message() : std::string("exists")));
  }
  kind_ = std::move(kind);
  option_ = std::move(option);
}

OutputSet::~OutputSet() {
  if (!committed_) Discard();
}

std::ostream& OutputSet::Open(const std::string& name) {
  KillPoint(("open " + name).c_str());
  const std::string path = (fs::path(staging_) / name).string();
  if (name.find('/') != std::string::npos) {  // FOLDER/NAME: the folder is made in the new one
    std::error_code ec;
    fs::create_directories(fs::path(path).parent_path(), ec);
    if (ec) throw std::runtime_error(path + ": cannot make its folder: " + ec.message());
  }
  auto stream = std::make_unique<std::ofstream>(path, std::ios::binary | std::ios::trunc);
  if (!*stream) throw std::runtime_error(path + ": cannot write: " + std::strerror(errno));
  files_.emplace_back(name, std::move(stream));
  return *files_.back().second;
}

void OutputSet::Write(const std::string& name, const std::string& content) {
  Open(name) << content;
  KillPoint(("wrote " + name).c_str());
}

void OutputSet::Commit() {
  for (auto& [name, stream] : files_) {
    KillPoint(("close " + name).c_str());
    stream->flush();
    if (!*stream) throw std::runtime_error(dir_ + "/" + name + ": write failed (disk full?)");
    stream->close();
    if (!*stream) throw std::runtime_error(dir_ + "/" + name + ": write failed (disk full?)");
  }
  // The target may have changed since the constructor looked (another run, a user).
  CheckOutputPath(dir_, option_, kind_);
  KillPoint("swap");
  std::error_code ec;
  if (!fs::exists(dir_, ec)) {
    if (::rename(staging_.c_str(), dir_.c_str()) != 0) {
      throw std::runtime_error(dir_ + ": cannot move the new folder in place: " +
                               std::strerror(errno));
    }
    committed_ = true;
    KillPoint("swapped");
    return;
  }
  errno = EINVAL;
  if (ExchangeAvailable() &&
      ::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, dir_.c_str(), RENAME_EXCHANGE) == 0) {
    committed_ = true;  // staging_ now holds the previous folder
    KillPoint("swapped");
    fs::remove_all(staging_, ec);
    KillPoint("removed previous");
    return;
  }
  if (errno != EINVAL && errno != ENOSYS && errno != ENOTSUP) {
    throw std::runtime_error(dir_ + ": cannot swap the new folder in: " + std::strerror(errno));
  }
  // No atomic exchange here: move the previous folder aside, the new one in, then drop the old.
  // Killed between the two renames, the next run into dir_ puts the previous folder back first.
  const std::string old = HiddenSibling(fs::path(dir_), "old", ::getpid());
  fs::remove_all(old, ec);
  if (::rename(dir_.c_str(), old.c_str()) != 0) {
    throw std::runtime_error(dir_ + ": cannot move the previous folder aside: " +
                             std::strerror(errno));
  }
  KillPoint("moved previous aside");
  if (::rename(staging_.c_str(), dir_.c_str()) != 0) {
    const int error = errno;
    ::rename(old.c_str(), dir_.c_str());  // put the previous result back
    throw std::runtime_error(dir_ + ": cannot move the new folder in place: " +
                             std::strerror(error));
  }
  committed_ = true;
  KillPoint("swapped");
  fs::remove_all(old, ec);
  KillPoint("removed previous");
}

void OutputSet::Discard() {
  files_.clear();
  std::error_code ec;
  if (!staging_.empty()) fs::remove_all(staging_, ec);
  RemoveCreated(created_parents_);
}

OutputFile::OutputFile(std::string path, std::string option) {
  const fs::path target = Target(path, option);
  RecoverLeftovers(target);
  CheckOutputPath(path, option, "");
  path_ = target.string();
  created_parents_ = CreateParent(target, option);
  temp_ = HiddenSibling(target, "new", ::getpid());
  stream_ = std::make_unique<std::ofstream>(temp_, std::ios::binary | std::ios::trunc);
  if (!*stream_) {
    const std::string reason = std::strerror(errno);
    RemoveCreated(created_parents_);
    throw ConfigError(option + " " + path + ": cannot write " + temp_ + ": " + reason);
  }
}

OutputFile::~OutputFile() {
  if (committed_) return;
  stream_.reset();
  std::error_code ec;
  fs::remove(temp_, ec);
  RemoveCreated(created_parents_);
}

void OutputFile::Commit() {
  KillPoint("close");
  stream_->flush();
  if (!*stream_) throw std::runtime_error(path_ + ": write failed (disk full?)");
  stream_->close();
  if (!*stream_) throw std::runtime_error(path_ + ": write failed (disk full?)");
  KillPoint("swap");
  if (::rename(temp_.c_str(), path_.c_str()) != 0) {
    throw std::runtime_error(path_ + ": cannot rename the new file in place: " +
                             std::strerror(errno));
  }
  committed_ = true;
  KillPoint("swapped");
}

}  // namespace wheelslam::common
