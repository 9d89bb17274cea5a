// CurveZMQ certificates as the ZeroMQ tools keep them (CZMQ's zcert, pyzmq's
// zmq.auth.create_certificates / load_certificate): NAME.key holds the public key,
// NAME.key_secret the public and the secret key, each as a quoted Z85 string (40
// characters) on a `public-key = "..."` / `secret-key = "..."` line. tcrl-keygen, the
// server's --curve-secret-key and --authorized-keys, and the clients' --server-key and
// --client-key all read and write this one format.
#pragma once

#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <zmq.hpp>

namespace tcrl::proto {

// A file that is not a usable certificate: the message names the file and what is wrong.
class CertificateError : public std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Keys in Z85 text; secret_key is empty for a public certificate.
struct CurveCertificate {
  std::string public_key;
  std::string secret_key;
};

// A new key pair from libzmq's generator.
CurveCertificate generate_certificate();

// Reads a certificate file. With need_secret the file must hold a secret key too, and
// the public key must be the one that secret key gives. Throws CertificateError.
CurveCertificate read_certificate(const std::filesystem::path& file, bool need_secret = false);

// Writes DIR/NAME.key and DIR/NAME.key_secret (the secret one readable by its owner
// only), creating DIR. Refuses to overwrite either unless overwrite. Throws
// CertificateError. Returns the two paths, public first.
std::vector<std::filesystem::path> write_certificate_pair(const std::filesystem::path& dir, const std::string& name,
                                                          const CurveCertificate& certificate, bool overwrite = false);

// The public keys of every DIR/*.key, by key, with the name each file gives it (its
// stem). Files that cannot be read are skipped and described in problems. Throws
// CertificateError when DIR is not a readable directory.
std::map<std::string, std::string> read_public_keys(const std::filesystem::path& dir,
                                                    std::vector<std::string>& problems);

// True for 40 characters of Z85 that decode to a 32-byte key.
bool is_curve_key(const std::string& z85);

// What a CURVE client needs: the server's public key (from its NAME.key, or any file
// with its public-key line) and the client's own pair (its NAME.key_secret).
struct CurveClientKeys {
  std::string server_public_key;
  CurveCertificate client;
};

// Reads both files. Throws CertificateError.
CurveClientKeys read_client_keys(const std::filesystem::path& server_key_file,
                                 const std::filesystem::path& client_key_file);

// Makes socket a CURVE client of that server; call before it connects.
void use_curve_client(zmq::socket_t& socket, const CurveClientKeys& keys);

}  // namespace tcrl::proto
