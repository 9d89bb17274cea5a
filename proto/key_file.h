// Reads a small configuration file (a certificate, the admin-keys list) without ever
// blocking on it: only a regular file is read, at most max_bytes of it. A FIFO, a device or
// an endless file is refused with a message that names it.
#pragma once

#include <cstddef>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace tcrl::proto {

class KeyFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The whole file. Throws KeyFileError when it cannot be opened, is not a regular file, or
// holds more than max_bytes.
std::string read_key_file(const std::filesystem::path& file, std::size_t max_bytes);

}  // namespace tcrl::proto
