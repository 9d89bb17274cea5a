// The main of tcrl-cartpole and tcrl-pendulum: flags, session set-up, the episode loop
// through tcrl-server, progress on stderr and the --json lines on stdout.
#pragma once

#include <string>

namespace tcrl::clients {

int env_client_main(int argc, char** argv, const std::string& env);

}  // namespace tcrl::clients
