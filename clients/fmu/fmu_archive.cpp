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

// More entries than this is no FMU (a real one has a few dozen to a few thousand).
constexpr zip_int64_t kMaxEntries = 100000;

std::string megabytes(std::uint64_t bytes) { return std::to_string(bytes >> 20) + " MB"; }

using Archive = std::unique_ptr<zip_t, decltype(&zip_discard)>;

Archive open_zip(const fs::path& path) {
  const std::string where = path.string();
  if (!fs::exists(path)) throw std::runtime_error(where + ": no such file");
  if (fs::is_directory(path)) throw std::runtime_error(where + ": is a directory, not an .fmu file");
  int code = 0;
  Archive archive(zip_open(where.c_str(), ZIP_RDONLY, &code), &zip_discard);
  if (!archive) {
    throw std::runtime_error(where + ": not an FMU: an FMU is a zip archive, and this file is not one (" +
                             zip_error_text(code) + ")");
  }
  return archive;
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

std::string read_archive_entry(const fs::path& path, const std::string& entry, std::uint64_t max_bytes) {
  const std::string where = path.string();
  const Archive archive = open_zip(path);
  zip_stat_t stat;
  zip_stat_init(&stat);
  if (zip_stat(archive.get(), entry.c_str(), 0, &stat) != 0) throw std::runtime_error(where + ": no " + entry);
  if ((stat.valid & ZIP_STAT_SIZE) != 0 && stat.size > max_bytes) {
    throw std::runtime_error(where + ": its " + entry + " would unpack to " + megabytes(stat.size) + ", more than " +
                             megabytes(max_bytes));
  }
  std::unique_ptr<zip_file_t, decltype(&zip_fclose)> in(zip_fopen(archive.get(), entry.c_str(), 0), &zip_fclose);
  if (!in) throw std::runtime_error(where + ": cannot read " + entry + ": " + zip_strerror(archive.get()));
  std::string text;
  std::vector<char> buffer(1 << 16);
  for (;;) {
    const zip_int64_t n = zip_fread(in.get(), buffer.data(), buffer.size());
    if (n < 0) throw std::runtime_error(where + ": " + entry + " is damaged");
    if (n == 0) break;
    if (text.size() + static_cast<std::uint64_t>(n) > max_bytes) {
      throw std::runtime_error(where + ": its " + entry + " unpacks to more than " + megabytes(max_bytes));
    }
    text.append(buffer.data(), static_cast<std::size_t>(n));
  }
  return text;
}

FmuArchive::FmuArchive(const fs::path& path, std::uint64_t max_unpacked_bytes) {
  const std::string where = path.string();
  const Archive archive = open_zip(path);
  const zip_int64_t entries = zip_get_num_entries(archive.get(), 0);
  if (entries > kMaxEntries) {
    throw std::runtime_error(where + ": has " + std::to_string(entries) + " entries, more than an FMU has (at most " +
                             std::to_string(kMaxEntries) + ")");
  }
  // What the entries say they unpack to, before anything is written.
  std::uint64_t declared = 0;
  for (zip_int64_t i = 0; i < entries; ++i) {
    zip_stat_t stat;
    zip_stat_init(&stat);
    if (zip_stat_index(archive.get(), static_cast<zip_uint64_t>(i), 0, &stat) == 0 && (stat.valid & ZIP_STAT_SIZE) != 0) {
      declared += stat.size;
    }
  }
  if (declared > max_unpacked_bytes) {
    throw std::runtime_error(where + ": would unpack to " + megabytes(declared) + ", more than the " +
                             megabytes(max_unpacked_bytes) + " allowed (--max-unpacked-mb)");
  }
  std::string pattern = (fs::temp_directory_path() / "tcrl-fmu-XXXXXX").string();
  if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("cannot make a temporary directory for " + where);
  dir_ = pattern;
  try {
    std::vector<char> buffer(1 << 16);
    std::uint64_t written = 0;  // counted as written too: an entry's header may lie about its size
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
        written += static_cast<std::uint64_t>(n);
        if (written > max_unpacked_bytes) {
          throw std::runtime_error(where + ": unpacks to more than the " + megabytes(max_unpacked_bytes) +
                                   " allowed (--max-unpacked-mb)");
        }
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
