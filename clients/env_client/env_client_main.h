// The main of the bundled env clients (tcrl-cartpole, tcrl-pendulum, tcrl-cooling):
// flags, session set-up, the episode loop through tcrl-server, progress on stderr and the
// --json lines on stdout; --baseline runs the env's rule-based controller without a server.
#pragma once

#include <string>
#include <vector>

namespace tcrl::clients {

// env is the default environment; variants, when given, are the names --env may choose.
int env_client_main(int argc, char** argv, const std::string& env, const std::vector<std::string>& variants = {});

}  // namespace tcrl::clients
