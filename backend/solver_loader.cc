// Loading the solver module (solver_module.h): no Ceres symbols here.
#include <dlfcn.h>
#include <elf.h>
#include <unistd.h>

#include <climits>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "backend/solver_module.h"

namespace wheelslam::backend {
namespace {

std::string BesideExecutable(const char* name) {
  char buffer[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buffer, sizeof buffer - 1);
  if (n <= 0) return name;  // dlopen's own search then
  buffer[n] = '\0';
  return (std::filesystem::path(buffer).parent_path() / name).string();
}

// dlopen maps the file: a truncated one faults (SIGBUS) inside it. Check first that the ELF
// header, the program headers and every loaded segment lie inside the file.
void CheckElfFile(const std::string& path) {
  const auto fail = [&path](const std::string& what) {
    throw std::runtime_error("cannot load the solver module " + path + ": " + what +
                             " (rebuild wheelslam; runs with backend.enabled=false do not need it)");
  };
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) return;  // missing: dlopen says so
  std::ifstream in(path, std::ios::binary);
  Elf64_Ehdr header{};
  if (size < sizeof header || !in.read(reinterpret_cast<char*>(&header), sizeof header) ||
      std::memcmp(header.e_ident, ELFMAG, SELFMAG) != 0 || header.e_ident[EI_CLASS] != ELFCLASS64) {
    fail("not a 64-bit ELF file");
  }
  const auto inside = [size](uint64_t offset, uint64_t bytes) {
    return offset <= size && bytes <= size - offset;
  };
  if (header.e_phentsize != sizeof(Elf64_Phdr) ||
      !inside(header.e_phoff, uint64_t{header.e_phnum} * sizeof(Elf64_Phdr)) ||
      (header.e_shoff != 0 && !inside(header.e_shoff, uint64_t{header.e_shnum} * header.e_shentsize))) {
    fail("truncated (" + std::to_string(size) + " bytes)");
  }
  std::vector<Elf64_Phdr> segments(header.e_phnum);
  in.seekg(static_cast<std::streamoff>(header.e_phoff));
  if (!in.read(reinterpret_cast<char*>(segments.data()),
               static_cast<std::streamsize>(segments.size() * sizeof(Elf64_Phdr)))) {
    fail("truncated (" + std::to_string(size) + " bytes)");
  }
  for (const Elf64_Phdr& segment : segments) {
    if (segment.p_type == PT_LOAD && !inside(segment.p_offset, segment.p_filesz)) {
      fail("truncated (" + std::to_string(size) + " bytes)");
    }
  }
}

const SolverModule& Load(const std::string& path) {
  CheckElfFile(path);
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) {
    const bool by_name = path.find('/') == std::string::npos;
    throw std::runtime_error(
        "cannot load the solver module " + path + ": " + dlerror() +
        (by_name ? " (looked for beside the executable, then in the library path; "
                   "WHEELSLAM_SOLVER_MODULE names the file)"
                 : "") +
        " (it is built beside the wheelslam executable and installed in its library folder; "
        "runs with backend.enabled=false do not need it)");
  }
  using Entry = const SolverModule* (*)();
  auto entry = reinterpret_cast<Entry>(dlsym(handle, "wheelslam_solver_module"));
  const SolverModule* module = entry != nullptr ? entry() : nullptr;
  const SolverModule expected;
  if (module == nullptr || module->abi_version != expected.abi_version ||
      module->backend_options_size != expected.backend_options_size ||
      module->g2o_graph_size != expected.g2o_graph_size || module->make_smoother == nullptr ||
      module->solve_g2o == nullptr) {
    dlclose(handle);
    throw std::runtime_error(path + ": not a solver module of this build (rebuild wheelslam)");
  }
  return *module;  // the module stays loaded for the life of the process
}

// The folders the dynamic linker searches for the libraries of the object that holds this code
// (LD_LIBRARY_PATH, its RUNPATH with $ORIGIN expanded, the system folders), read with dlinfo.
// dlopen by name would search them too, but under the sanitizers dlopen is intercepted and then
// searches the sanitizer runtime's folders instead, so the file is found here and opened by path.
std::vector<std::string> LibrarySearchDirs() {
  std::vector<std::string> dirs;
  Dl_info info{};
  void* self = nullptr;
  if (dladdr(reinterpret_cast<void*>(&BesideExecutable), &info) != 0 && info.dli_fname != nullptr) {
    self = dlopen(info.dli_fname, RTLD_LAZY | RTLD_NOLOAD);  // a shared object (the Python module)
  }
  if (self == nullptr) self = dlopen(nullptr, RTLD_LAZY);  // the program itself
  if (self == nullptr) return dirs;
  Dl_serinfo size{};
  if (dlinfo(self, RTLD_DI_SERINFOSIZE, &size) == 0 && size.dls_size >= sizeof(Dl_serinfo)) {
    std::vector<char> buffer(size.dls_size);
    auto* serinfo = reinterpret_cast<Dl_serinfo*>(buffer.data());
    serinfo->dls_size = size.dls_size;
    serinfo->dls_cnt = size.dls_cnt;
    if (dlinfo(self, RTLD_DI_SERINFO, serinfo) == 0) {
      for (unsigned i = 0; i < serinfo->dls_cnt; ++i) {
        if (serinfo->dls_serpath[i].dls_name != nullptr) {
          dirs.emplace_back(serinfo->dls_serpath[i].dls_name);
        }
      }
    }
  }
  dlclose(self);
  return dirs;
}

// Where the module is looked for when no path is given: WHEELSLAM_SOLVER_MODULE (a file), the
// file beside the running executable (the build tree, a copied program), else the dynamic
// linker's folders for this code's object: LD_LIBRARY_PATH, its RUNPATH (the installed
// program's $ORIGIN/../lib; a program linked against the installed library: the library
// folder, which wheelslamConfig.cmake and wheelslam.pc add; the Python module's own), the
// system folders; else the bare name (dlopen's own search, and its error).
std::string DefaultModulePath() {
  const char* env = std::getenv("WHEELSLAM_SOLVER_MODULE");
  if (env != nullptr && *env != '\0') return env;
  const std::string beside = BesideExecutable(kSolverModuleName);
  std::error_code ec;
  if (std::filesystem::exists(beside, ec)) return beside;
  for (const std::string& dir : LibrarySearchDirs()) {
    const std::string candidate = (std::filesystem::path(dir) / kSolverModuleName).string();
    if (std::filesystem::exists(candidate, ec)) return candidate;
  }
  return kSolverModuleName;
}

}  // namespace

const SolverModule& LoadSolverModule(const std::string& module_path) {
  // Loaded once, thread-safely; a failed load throws and is tried again on the next call.
  static const SolverModule& module = Load(module_path.empty() ? DefaultModulePath() : module_path);
  return module;
}

}  // namespace wheelslam::backend
