// An FMU's zip archive unpacked into a private temporary directory (libzip), which is
// removed again when the archive object goes: dlopen needs the binary as a file, and an
// FMU may read its resources/ folder. Entries that would land outside the directory
// (absolute paths, "..") are refused.
#pragma once

#include <filesystem>
#include <string>

namespace tcrl::fmu {

class FmuArchive {
 public:
  // Throws std::runtime_error naming path: missing, not a zip, unsafe or unreadable entry.
  explicit FmuArchive(const std::filesystem::path& path);
  ~FmuArchive();
  FmuArchive(const FmuArchive&) = delete;
  FmuArchive& operator=(const FmuArchive&) = delete;

  const std::filesystem::path& dir() const { return dir_; }
  // The text of a file of the archive, or throws std::runtime_error naming it.
  std::string read_text(const std::string& relative) const;

 private:
  std::filesystem::path dir_;
};

}  // namespace tcrl::fmu
