// tcrl-keygen: makes a CurveZMQ key pair as ZeroMQ certificate files, DIR/NAME.key (the
// public key, to hand out) and DIR/NAME.key_secret (to keep), in the format pyzmq and
// CZMQ read. One pair for the server, one per client machine.
#include <iostream>

#include <CLI/CLI.hpp>

#include "proto/curve_certificate.h"

int main(int argc, char** argv) {
  CLI::App app{"tcrl-keygen: writes a CurveZMQ key pair, DIR/NAME.key (public: give it to the other side) and\n"
               "DIR/NAME.key_secret (secret: readable by you only). tcrl-server takes its own NAME.key_secret as\n"
               "--curve-secret-key and a directory of the clients' NAME.key files as --authorized-keys; a client\n"
               "takes the server's NAME.key as --server-key and its own NAME.key_secret as --client-key.",
               "tcrl-keygen"};
  std::string dir;
  std::string name;
  bool force = false;
  app.add_option("DIR", dir, "directory for the two files (made if missing)")->required();
  app.add_option("NAME", name, "the pair's name, such as the machine's (the files are NAME.key and NAME.key_secret)")
      ->required();
  app.add_flag("--force", force, "overwrite an existing pair of that name");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "tcrl-keygen: " << e.what() << " (see --help)\n";
    return 2;
  }
  try {
    const auto certificate = tcrl::proto::generate_certificate();
    const auto files = tcrl::proto::write_certificate_pair(dir, name, certificate, force);
    std::cout << "public key " << certificate.public_key << "\n"
              << "wrote " << files[0].string() << " (public) and " << files[1].string() << " (secret)\n";
  } catch (const std::exception& e) {
    std::cerr << "tcrl-keygen: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
