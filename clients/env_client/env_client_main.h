// The main of the bundled env clients (tcrl-cartpole, tcrl-pendulum, tcrl-cooling):
// flags, session set-up, the episode loop through tcrl-server, progress on stderr and the
// --json lines on stdout; --baseline runs the env's rule-based controller without a server.
#pragma once

#include <functional>
#include <utility>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "clients/run_options.h"

namespace tcrl::clients {

// What one env client adds to the shared main.
struct EnvClient {
  explicit EnvClient(std::string env_name, std::vector<std::string> env_variants = {})
      : env(std::move(env_name)), variants(std::move(env_variants)) {}

  std::string env;                    // the default environment, and the program's name tcrl-<env>
  std::vector<std::string> variants;  // the names --env may choose; empty: no --env
  std::string about;                  // --help's first lines; empty: the bundled envs' text
  std::string footer;                 // --help's last lines
  // Adds the client's own flags (tcrl-fmu's --fmu, --map ...), before parsing.
  std::function<void(CLI::App&)> add_flags;
  // After parsing, before the run options are finished: sets up the client's environment
  // in options, or does the client's whole job and returns its exit code. Throws
  // std::exception with a one-line message for exit status 2.
  std::function<std::optional<int>(RunOptions&)> prepare;
  // Told the session's id once it is known.
  std::function<void(const std::string&)> on_session;
};

int env_client_main(int argc, char** argv, const EnvClient& client);

}  // namespace tcrl::clients
