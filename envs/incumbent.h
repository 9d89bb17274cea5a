// A building plant's incumbent controller as a function of the observation: what the plant
// runs today, which a residual learner corrects (clients/residual.h) and --baseline runs.
// The env's simple baseline, or its tunable rule (envs/cooling_rule.h, envs/heating_rule.h)
// with given parameters, in the terms of the env's variant. No I/O.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "envs/environment.h"

namespace tcrl::envs {

using Incumbent = std::function<EnvAction(const std::vector<double>& obs)>;

// The simple baseline of env (Environment::baseline_action) without a rule; with one, the
// tunable rule of env's plant with these parameters. Throws std::invalid_argument for an
// env that has no rule (cart-pole, pendulum) or a rule of the wrong length or not finite.
Incumbent make_incumbent(const std::string& env, const std::optional<std::vector<double>>& rule);

}  // namespace tcrl::envs
