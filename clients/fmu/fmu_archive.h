// An FMU's zip archive unpacked into a private temporary directory (libzip), which is
// removed again when the archive object goes: dlopen needs the binary as a file, and an
// FMU may read its resources/ folder. Entries that would land outside the directory
// (absolute paths, "..") are refused, and so is an archive that would unpack to more than
// a cap (a zip bomb), checked before anything is written and again while writing.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

namespace tcrl::fmu {

// The default cap on what an FMU unpacks to (tcrl-fmu --max-unpacked-mb).
constexpr std::uint64_t kDefaultMaxUnpackedBytes = 2048ull << 20;

// One entry of the zip archive at path, read into memory without unpacking the rest (what
// --describe needs of an FMU: its modelDescription.xml). Throws std::runtime_error naming
// path: missing, not a zip, no such entry, or more than max_bytes.
std::string read_archive_entry(const std::filesystem::path& path, const std::string& entry, std::uint64_t max_bytes);

class FmuArchive {
 public:
  // Throws std::runtime_error naming path: missing, not a zip, unsafe or unreadable entry,
  // more entries than a real FMU has, or more than max_unpacked_bytes unpacked.
  explicit FmuArchive(const std::filesystem::path& path, std::uint64_t max_unpacked_bytes = kDefaultMaxUnpackedBytes);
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
