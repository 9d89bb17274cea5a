#include "proto/curve_certificate.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <fstream>
#include <optional>
#include <sstream>

#include <zmq.h>

#include "proto/key_file.h"

namespace tcrl::proto {
namespace {

// A ZeroMQ certificate is a few hundred bytes; anything much larger is not one.
constexpr std::size_t kMaxCertificateBytes = 64 * 1024;

// The text after `key =` on a certificate line, its quotes and blanks stripped.
std::optional<std::string> value_of(const std::string& line, const std::string& key) {
  if (line.compare(0, key.size(), key) != 0) return std::nullopt;
  const auto equals = line.find('=', key.size());
  if (equals == std::string::npos || line.find_first_not_of(" \t", key.size()) != equals) return std::nullopt;
  const std::string strip = " \t\r'\"";
  const auto first = line.find_first_not_of(strip, equals + 1);
  if (first == std::string::npos) return std::string();
  const auto last = line.find_last_not_of(strip);
  return line.substr(first, last - first + 1);
}

std::string trimmed(const std::string& s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string::npos) return {};
  return s.substr(first, s.find_last_not_of(" \t\r") - first + 1);
}

std::string local_time_text() {
  const std::time_t now = std::time(nullptr);
  std::tm parts{};
  localtime_r(&now, &parts);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%d %H:%M:%S", &parts);
  return text;
}

// The file's text, made readable by its owner only when secret.
void write_file(const std::filesystem::path& file, const std::string& text, bool secret, bool overwrite) {
  const int flags = O_WRONLY | O_CREAT | O_CLOEXEC | (overwrite ? O_TRUNC : O_EXCL);
  const int fd = ::open(file.c_str(), flags, secret ? 0600 : 0644);
  if (fd < 0) {
    const int error = errno;
    throw CertificateError("cannot write " + file.string() + ": " + std::strerror(error) +
                           (error == EEXIST ? " (choose another name, or remove the old pair first)" : ""));
  }
  bool ok = (!secret || ::fchmod(fd, 0600) == 0);
  std::size_t done = 0;
  while (ok && done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    ok = n > 0;
    if (ok) done += static_cast<std::size_t>(n);
  }
  const int error = errno;
  if (::close(fd) != 0) ok = false;
  if (!ok) throw CertificateError("cannot write " + file.string() + ": " + std::strerror(error));
}

}  // namespace

bool is_curve_key(const std::string& z85) {
  if (z85.size() != 40) return false;
  std::uint8_t key[32];
  return zmq_z85_decode(key, z85.c_str()) != nullptr;
}

CurveCertificate generate_certificate() {
  char public_key[41];
  char secret_key[41];
  if (zmq_curve_keypair(public_key, secret_key) != 0) {
    throw CertificateError(std::string("cannot make a CURVE key pair: ") + zmq_strerror(zmq_errno()));
  }
  return {public_key, secret_key};
}

CurveCertificate read_certificate(const std::filesystem::path& file, bool need_secret) {
  std::istringstream in;
  try {
    in.str(read_key_file(file, kMaxCertificateBytes));
  } catch (const KeyFileError& e) {
    throw CertificateError(std::string("certificate: ") + e.what());
  }
  CurveCertificate certificate;
  std::string line;
  while (std::getline(in, line)) {
    line = trimmed(line);
    if (line.empty() || line[0] == '#') continue;
    if (auto v = value_of(line, "public-key")) certificate.public_key = *v;
    if (auto v = value_of(line, "secret-key")) certificate.secret_key = *v;
  }
  const std::string what = "certificate " + file.string();
  if (certificate.public_key.empty()) {
    throw CertificateError(what + " has no public-key line (expected a ZeroMQ certificate, as tcrl-keygen writes)");
  }
  if (!is_curve_key(certificate.public_key)) {
    throw CertificateError(what + ": its public-key is not a CURVE key (40 characters of Z85)");
  }
  if (certificate.secret_key.empty()) {
    if (need_secret) {
      throw CertificateError(what + " holds no secret-key: give the NAME.key_secret file, not NAME.key");
    }
    return certificate;
  }
  if (!is_curve_key(certificate.secret_key)) {
    throw CertificateError(what + ": its secret-key is not a CURVE key (40 characters of Z85)");
  }
  char derived[41];
  if (zmq_curve_public(derived, certificate.secret_key.c_str()) != 0 || certificate.public_key != derived) {
    throw CertificateError(what + ": its public-key is not the one its secret-key gives");
  }
  return certificate;
}

std::vector<std::filesystem::path> write_certificate_pair(const std::filesystem::path& dir, const std::string& name,
                                                          const CurveCertificate& certificate, bool overwrite) {
  if (name.empty() || name.find('/') != std::string::npos || name == "." || name == "..") {
    throw CertificateError("\"" + name + "\" cannot name a certificate: use a plain file name, such as the host's");
  }
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw CertificateError("cannot make directory " + dir.string() + ": " + ec.message());
  const std::string banner = "#   ****  Generated on " + local_time_text() + " by tcrl-keygen  ****\n";
  const std::string public_text = banner +
                                  "#   ZeroMQ CURVE Public Certificate\n"
                                  "#   Give this file to the servers (or clients) that must admit its owner.\n\n"
                                  "metadata\ncurve\n    public-key = \"" +
                                  certificate.public_key + "\"\n";
  const std::string secret_text = banner +
                                  "#   ZeroMQ CURVE **Secret** Certificate\n"
                                  "#   Keep this file to yourself: whoever reads it can act as its owner.\n\n"
                                  "metadata\ncurve\n    public-key = \"" +
                                  certificate.public_key + "\"\n    secret-key = \"" + certificate.secret_key + "\"\n";
  const auto public_file = dir / (name + ".key");
  const auto secret_file = dir / (name + ".key_secret");
  if (!overwrite) {  // neither is written when either is there
    for (const auto& f : {public_file, secret_file}) {
      if (std::filesystem::exists(f)) {
        throw CertificateError(f.string() + " already exists (choose another name, or remove the old pair first)");
      }
    }
  }
  write_file(secret_file, secret_text, true, overwrite);
  write_file(public_file, public_text, false, overwrite);
  return {public_file, secret_file};
}

CurveClientKeys read_client_keys(const std::filesystem::path& server_key_file,
                                 const std::filesystem::path& client_key_file) {
  return {read_certificate(server_key_file).public_key, read_certificate(client_key_file, true)};
}

void use_curve_client(zmq::socket_t& socket, const CurveClientKeys& keys) {
  socket.set(zmq::sockopt::curve_serverkey, keys.server_public_key);
  socket.set(zmq::sockopt::curve_publickey, keys.client.public_key);
  socket.set(zmq::sockopt::curve_secretkey, keys.client.secret_key);
}

std::map<std::string, std::string> read_public_keys(const std::filesystem::path& dir,
                                                    std::vector<std::string>& problems) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    throw CertificateError("the authorized keys directory " + dir.string() + " is not a directory" +
                           (ec ? ": " + ec.message() : ""));
  }
  std::vector<std::filesystem::path> files;
  std::filesystem::directory_iterator it(dir, ec);
  if (ec) throw CertificateError("cannot read directory " + dir.string() + ": " + ec.message());
  for (const auto& entry : it) {
    if (entry.path().extension() == ".key") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  std::map<std::string, std::string> keys;
  for (const auto& file : files) {
    try {
      keys.emplace(read_certificate(file).public_key, file.stem().string());
    } catch (const CertificateError& e) {
      problems.emplace_back(e.what());
    }
  }
  return keys;
}

}  // namespace tcrl::proto
