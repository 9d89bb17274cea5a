#include "proto/key_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace tcrl::proto {

std::string read_key_file(const std::filesystem::path& file, std::size_t max_bytes) {
  // O_NONBLOCK: opening a FIFO with no writer must not wait; fstat then tells what it is.
  const int fd = ::open(file.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw KeyFileError("cannot read " + file.string() + ": " + std::strerror(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) throw KeyFileError("cannot read " + file.string() + ": " + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) throw KeyFileError(file.string() + " is not a regular file: not read");
  std::string text;
  char buffer[4096];
  for (;;) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw KeyFileError("cannot read " + file.string() + ": " + std::strerror(errno));
    if (n == 0) break;
    text.append(buffer, static_cast<std::size_t>(n));
    if (text.size() > max_bytes) {
      throw KeyFileError(file.string() + " is larger than " + std::to_string(max_bytes) + " bytes: not read");
    }
  }
  return text;
}

}  // namespace tcrl::proto
