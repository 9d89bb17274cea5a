// One checkpoint file on disk. Layout: "TCRLCKPT" magic, the format number (u64), the
// metadata JSON (u64 size, bytes), the learning state (u64 size, bytes), then a CRC-32 of
// everything before it. Written with POSIX calls whose every failure is an error naming
// the file and the system's reason; read in streaming passes, never whole in memory.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

namespace tcrl::service {

// A checkpoint that cannot be written, read or trusted.
class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Writes the file and flushes it to disk (fsync), creating or replacing it. Throws
// CheckpointError ("cannot write FILE: No space left on device", say); the caller removes
// what a failed write left.
void write_checkpoint_file(const std::filesystem::path& file, std::uint64_t format, const std::string& metadata,
                           const std::string& state);

// Flushes a directory's entries (a rename into it) to disk. Throws CheckpointError.
void sync_directory(const std::filesystem::path& dir);

// The metadata JSON of a checkpoint file, read without checking the CRC (so without
// reading the whole file): for hints only, never for what is restored. Empty when the
// file cannot be read or is not a checkpoint.
std::string unverified_metadata(const std::filesystem::path& file);

// Reads a checkpoint file: the constructor checks the magic and the CRC in one pass over
// the file and reads the format and the metadata; state() is then positioned at the
// learning state's first byte. Throws CheckpointError on a file that is not a checkpoint,
// is truncated or corrupt.
class CheckpointFileReader {
 public:
  explicit CheckpointFileReader(const std::filesystem::path& file);

  std::uint64_t format() const { return format_; }
  const std::string& metadata() const { return metadata_; }
  std::istream& state() { return in_; }
  std::uint64_t state_size() const { return state_size_; }
  // Throws CheckpointError unless the learning state was read exactly to its end.
  void check_state_consumed();

 private:
  std::filesystem::path file_;
  std::ifstream in_;
  std::uint64_t format_ = 0;
  std::string metadata_;
  std::uint64_t state_size_ = 0;
  std::streamoff state_begin_ = 0;
};

}  // namespace tcrl::service
