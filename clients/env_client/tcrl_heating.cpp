// tcrl-heating: the heat-pump office benchmark (envs/HEATING.md) as an environment process
// of tcrl-server. --env heating (a compressor stage and the slab/fan-coil split: tc-hybrid
// or hybrid), heating-stage (the stage alone: tc-dqn or dqn), heating-modulating (a
// modulating compressor: tc-ddpg or ddpg); --baseline runs the simple thermostat.
#include "clients/env_client/env_client_main.h"

int main(int argc, char** argv) {
  return tcrl::clients::env_client_main(argc, argv, tcrl::clients::EnvClient("heating", {"heating", "heating-stage", "heating-modulating"}));
}
