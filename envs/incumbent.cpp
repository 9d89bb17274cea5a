#include "envs/incumbent.h"

#include <memory>
#include <stdexcept>

#include "envs/cooling_rule.h"
#include "envs/heating_rule.h"

namespace tcrl::envs {

Incumbent make_incumbent(const std::string& env, const std::optional<std::vector<double>>& rule) {
  std::shared_ptr<const Environment> plant = make_environment(env);
  const bool cooling = env.rfind("cooling", 0) == 0, heating = env.rfind("heating", 0) == 0;
  if (!cooling && !heating) {
    throw std::invalid_argument(env + " has no incumbent controller: only the building plants (cooling, heating) have one");
  }
  if (!rule) return [plant](const std::vector<double>& obs) { return plant->baseline_action(obs); };
  if (cooling) {
    const auto r = CoolingRule::from_vector(*rule);
    return [r, env](const std::vector<double>& obs) { return variant_action(env, r.act(obs)); };
  }
  const auto r = HeatingRule::from_vector(*rule);
  return [r, env](const std::vector<double>& obs) { return variant_action(env, r.act(obs)); };
}

}  // namespace tcrl::envs
