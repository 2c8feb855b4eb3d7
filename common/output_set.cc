#include "common/output_set.h"

#include <filesystem>
#include <stdexcept>
#include <system_error>
#include <unistd.h>

namespace wheelslam::common {

namespace fs = std::filesystem;

OutputSet::OutputSet(std::string dir) : dir_(std::move(dir)) {
  std::error_code ec;
  if (!fs::exists(dir_, ec)) {
    fs::create_directories(dir_, ec);
    if (ec) throw std::runtime_error(dir_ + ": cannot create output folder: " + ec.message());
    created_dir_ = true;
  } else if (!fs::is_directory(dir_, ec)) {
    throw std::runtime_error(dir_ + ": output path exists and is not a folder");
  }
}

OutputSet::~OutputSet() {
  if (!committed_) Discard();
}

std::string OutputSet::PathOf(const std::string& name) const {
  return (fs::path(dir_) / name).string();
}

std::ostream& OutputSet::Open(const std::string& name) {
  Pending p;
  p.final_path = PathOf(name);
  p.temp_path = PathOf("." + name + ".tmp-" + std::to_string(::getpid()));
  p.stream = std::make_unique<std::ofstream>(p.temp_path, std::ios::binary | std::ios::trunc);
  if (!*p.stream) throw std::runtime_error(p.temp_path + ": cannot write");
  pending_.push_back(std::move(p));
  return *pending_.back().stream;
}

void OutputSet::Write(const std::string& name, const std::string& content) {
  Open(name) << content;
}

void OutputSet::Commit() {
  for (Pending& p : pending_) {
    p.stream->flush();
    if (!*p.stream) throw std::runtime_error(p.temp_path + ": write failed (disk full?)");
    p.stream->close();
  }
  for (Pending& p : pending_) {
    std::error_code ec;
    fs::rename(p.temp_path, p.final_path, ec);
    if (ec) throw std::runtime_error(p.final_path + ": cannot rename: " + ec.message());
  }
  committed_ = true;
}

void OutputSet::Discard() {
  std::error_code ec;
  for (Pending& p : pending_) {
    if (p.stream) p.stream->close();
    fs::remove(p.temp_path, ec);
  }
  pending_.clear();
  if (created_dir_ && fs::is_empty(dir_, ec)) fs::remove(dir_, ec);
}

}  // namespace wheelslam::common
