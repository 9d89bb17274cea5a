// tcrl-cooling: the cooling-plant benchmark (envs/COOLING.md) as an environment process of
// tcrl-server. --env cooling (a set-point and two valves: tc-hybrid or hybrid),
// cooling-setpoint (valves fixed: tc-dqn or dqn), cooling-valves (set-point fixed: tc-ddpg
// or ddpg); --baseline runs the documented rule-based controller on the same seeds.
#include "clients/env_client/env_client_main.h"

int main(int argc, char** argv) {
  return tcrl::clients::env_client_main(argc, argv, tcrl::clients::EnvClient("cooling", {"cooling", "cooling-setpoint", "cooling-valves"}));
}
