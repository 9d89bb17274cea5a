#include "clients/fmu/fmu_archive.h"

#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <zip.h>

namespace tcrl::fmu {
namespace {

namespace fs = std::filesystem;

std::string zip_error_text(int code) {
  zip_error_t error;
  zip_error_init_with_code(&error, code);
  std::string text = zip_error_strerror(&error);
  zip_error_fini(&error);
  return text;
}

// A relative path that stays inside the directory it is unpacked into.
bool safe_entry(const std::string& name) {
  if (name.empty() || name.front() == '/' || name.find('\\') != std::string::npos) return false;
  for (const auto& part : fs::path(name)) {
    if (part == "..") return false;
  }
  return true;
}

}  // namespace

FmuArchive::FmuArchive(const fs::path& path) {
  const std::string where = path.string();
  if (!fs::exists(path)) throw std::runtime_error(where + ": no such file");
  if (fs::is_directory(path)) throw std::runtime_error(where + ": is a directory, not an .fmu file");
  int code = 0;
  std::unique_ptr<zip_t, decltype(&zip_discard)> archive(zip_open(where.c_str(), ZIP_RDONLY, &code), &zip_discard);
  if (!archive) {
    throw std::runtime_error(where + ": not an FMU: an FMU is a zip archive, and this file is not one (" +
                             zip_error_text(code) + ")");
  }
  std::string pattern = (fs::temp_directory_path() / "tcrl-fmu-XXXXXX").string();
  if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("cannot make a temporary directory for " + where);
  dir_ = pattern;
  try {
    const zip_int64_t entries = zip_get_num_entries(archive.get(), 0);
    std::vector<char> buffer(1 << 16);
    for (zip_int64_t i = 0; i < entries; ++i) {
      const char* raw = zip_get_name(archive.get(), static_cast<zip_uint64_t>(i), 0);
      const std::string name = raw ? raw : "";
      if (!safe_entry(name)) throw std::runtime_error(where + ": refused archive entry \"" + name + "\" (outside the FMU)");
      const fs::path target = dir_ / name;
      if (name.back() == '/') {
        fs::create_directories(target);
        continue;
      }
      fs::create_directories(target.parent_path());
      std::unique_ptr<zip_file_t, decltype(&zip_fclose)> in(zip_fopen_index(archive.get(), static_cast<zip_uint64_t>(i), 0),
                                                            &zip_fclose);
      if (!in) throw std::runtime_error(where + ": cannot read archive entry " + name + ": " + zip_strerror(archive.get()));
      std::ofstream out(target, std::ios::binary);
      if (!out) throw std::runtime_error("cannot write " + target.string() + " while unpacking " + where);
      for (;;) {
        const zip_int64_t n = zip_fread(in.get(), buffer.data(), buffer.size());
        if (n < 0) throw std::runtime_error(where + ": archive entry " + name + " is damaged");
        if (n == 0) break;
        out.write(buffer.data(), n);
      }
      if (!out) throw std::runtime_error("writing " + target.string() + " failed while unpacking " + where);
    }
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
    throw;
  }
}

FmuArchive::~FmuArchive() {
  std::error_code ignored;
  fs::remove_all(dir_, ignored);
}

std::string FmuArchive::read_text(const std::string& relative) const {
  std::ifstream in(dir_ / relative, std::ios::binary);
  if (!in) throw std::runtime_error("no " + relative);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace tcrl::fmu
