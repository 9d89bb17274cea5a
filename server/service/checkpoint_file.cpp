#include "service/checkpoint_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>
#include <vector>

#include <zlib.h>

namespace tcrl::service {
namespace {

constexpr char kMagic[] = "TCRLCKPT";
constexpr std::size_t kMagicSize = 8;
constexpr std::size_t kChunk = 1 << 20;
// Metadata is a page of JSON plus the kept returns; more is not a checkpoint of ours.
constexpr std::uint64_t kMaxMetadata = std::uint64_t{1} << 28;

std::string system_error(const std::string& what, const std::filesystem::path& path) {
  return "cannot " + what + " " + path.string() + ": " + std::strerror(errno);
}

std::uint32_t crc_update(std::uint32_t crc, const char* data, std::size_t n) {
  while (n > 0) {
    const uInt part = static_cast<uInt>(std::min<std::size_t>(n, kChunk));
    crc = static_cast<std::uint32_t>(crc32(crc, reinterpret_cast<const Bytef*>(data), part));
    data += part;
    n -= part;
  }
  return crc;
}

// Writes to a file descriptor, keeping the running CRC of what was written.
class CrcWriter {
 public:
  CrcWriter(int fd, const std::filesystem::path& file) : fd_(fd), file_(file) {}
  void write(const char* data, std::size_t n) {
    crc_ = crc_update(crc_, data, n);
    raw(data, n);
  }
  void u64(std::uint64_t v) { write(reinterpret_cast<const char*>(&v), sizeof v); }
  void block(const std::string& s) {
    u64(s.size());
    write(s.data(), s.size());
  }
  void raw(const char* data, std::size_t n) {
    while (n > 0) {
      const ssize_t written = ::write(fd_, data, std::min(n, kChunk));
      if (written < 0) {
        if (errno == EINTR) continue;
        throw CheckpointError(system_error("write", file_));
      }
      data += written;
      n -= static_cast<std::size_t>(written);
    }
  }
  std::uint32_t crc() const { return crc_; }

 private:
  int fd_;
  const std::filesystem::path& file_;
  std::uint32_t crc_ = static_cast<std::uint32_t>(crc32(0L, Z_NULL, 0));
};

struct FileDescriptor {
  int fd;
  ~FileDescriptor() {
    if (fd >= 0) ::close(fd);
  }
};

std::uint64_t read_u64(std::istream& in, const std::filesystem::path& file) {
  std::uint64_t v = 0;
  if (!in.read(reinterpret_cast<char*>(&v), sizeof v)) throw CheckpointError(file.string() + " is truncated");
  return v;
}

struct Header {
  std::uint64_t format;
  std::string metadata;
};

// What follows the magic: the format and the metadata block. Throws CheckpointError.
Header read_header(std::istream& in, const std::filesystem::path& file, std::uintmax_t size) {
  Header header{read_u64(in, file), {}};
  const std::uint64_t metadata_size = read_u64(in, file);
  if (metadata_size > kMaxMetadata || metadata_size > size) {
    throw CheckpointError(file.string() + " has a metadata block of " + std::to_string(metadata_size) + " bytes");
  }
  header.metadata.resize(metadata_size);
  if (!in.read(header.metadata.data(), static_cast<std::streamsize>(metadata_size))) {
    throw CheckpointError(file.string() + " is truncated");
  }
  return header;
}

}  // namespace

void write_checkpoint_file(const std::filesystem::path& file, std::uint64_t format, const std::string& metadata,
                           const std::string& state) {
  FileDescriptor out{::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644)};
  if (out.fd < 0) throw CheckpointError(system_error("create", file));
  CrcWriter writer(out.fd, file);
  writer.write(kMagic, kMagicSize);
  writer.u64(format);
  writer.block(metadata);
  writer.block(state);
  const std::uint32_t crc = writer.crc();
  writer.raw(reinterpret_cast<const char*>(&crc), sizeof crc);
  if (::fsync(out.fd) != 0) throw CheckpointError(system_error("flush", file));
  const int fd = std::exchange(out.fd, -1);
  if (::close(fd) != 0) throw CheckpointError(system_error("close", file));
}

std::string unverified_metadata(const std::filesystem::path& file) {
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(file, ec);
  std::ifstream in(file, std::ios::binary);
  char magic[kMagicSize];
  if (ec || !in.read(magic, kMagicSize) || std::memcmp(magic, kMagic, kMagicSize) != 0) return {};
  try {
    return read_header(in, file, size).metadata;
  } catch (const CheckpointError&) {
    return {};
  }
}

void sync_directory(const std::filesystem::path& dir) {
  FileDescriptor d{::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC)};
  if (d.fd < 0) throw CheckpointError(system_error("open", dir));
  if (::fsync(d.fd) != 0) throw CheckpointError(system_error("flush", dir));
}

CheckpointFileReader::CheckpointFileReader(const std::filesystem::path& file) : file_(file) {
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(file, ec);
  if (ec) throw CheckpointError("cannot read " + file.string() + ": " + ec.message());
  if (size < kMagicSize + 8 + 8 + 8 + 4) throw CheckpointError(file.string() + " is not a tcrl checkpoint (too short)");
  in_.open(file, std::ios::binary);
  if (!in_) throw CheckpointError(system_error("open", file));

  // Pass 1: the CRC of everything before the last 4 bytes, chunk by chunk.
  std::vector<char> chunk(kChunk);
  std::uint32_t crc = static_cast<std::uint32_t>(crc32(0L, Z_NULL, 0));
  std::uintmax_t left = size - 4;
  bool magic_checked = false;
  while (left > 0) {
    const std::size_t n = static_cast<std::size_t>(std::min<std::uintmax_t>(left, kChunk));
    if (!in_.read(chunk.data(), static_cast<std::streamsize>(n))) throw CheckpointError(file.string() + " is truncated");
    if (!magic_checked) {
      if (std::memcmp(chunk.data(), kMagic, kMagicSize) != 0) {
        throw CheckpointError(file.string() + " is not a tcrl checkpoint");
      }
      magic_checked = true;
    }
    crc = crc_update(crc, chunk.data(), n);
    left -= n;
  }
  std::uint32_t stored = 0;
  if (!in_.read(reinterpret_cast<char*>(&stored), sizeof stored)) throw CheckpointError(file.string() + " is truncated");
  if (crc != stored) throw CheckpointError(file.string() + " is corrupt (CRC mismatch)");

  // Pass 2: the header, then the reader stays at the learning state.
  in_.seekg(static_cast<std::streamoff>(kMagicSize));
  Header header = read_header(in_, file, size);
  format_ = header.format;
  metadata_ = std::move(header.metadata);
  state_size_ = read_u64(in_, file);
  state_begin_ = in_.tellg();
  if (static_cast<std::uintmax_t>(state_begin_) + state_size_ + 4 != size) {
    throw CheckpointError(file.string() + "'s learning state does not end where the file does");
  }
}

void CheckpointFileReader::check_state_consumed() {
  if (!in_ || in_.tellg() != state_begin_ + static_cast<std::streamoff>(state_size_)) {
    throw CheckpointError(file_.string() + "'s learning state has bytes its session did not read");
  }
}

}  // namespace tcrl::service
