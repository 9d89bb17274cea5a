// tcrl-pendulum: Pendulum-v1 as an environment process of tcrl-server.
#include "clients/env_client/env_client_main.h"

int main(int argc, char** argv) { return tcrl::clients::env_client_main(argc, argv, tcrl::clients::EnvClient("pendulum")); }
