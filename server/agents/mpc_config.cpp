// The mpc algorithm's config table (agents/config.h, MpcConfig) and the fields of it that
// must agree.
#include <algorithm>
#include <cmath>

#include "agents/config_fields.h"

namespace tcrl::agents {
namespace {

const std::string kFixedModel =
    "the plant model was built with these features and has learned on them; create a session to try another";
const std::string kFixedPlanner =
    "it sizes the planner's buffers, and the session's memory was admitted with them (horizon also sets the "
    "forecast's rows): create a session to try another value";

// What is wrong with a list of observation indices, if anything (obs_dim is the agent's check).
std::optional<std::string> index_error(const std::string& name, const std::vector<double>& values) {
  for (double v : values) {
    if (v < 0 || v != std::floor(v)) {
      return name + " holds " + number_text(v) + ": expected observation indices (whole numbers from 0)";
    }
  }
  return std::nullopt;
}

}  // namespace

std::vector<ConfigField> config_fields(MpcConfig& c) {
  std::vector<ConfigField> fields = {
      int_field("horizon", c.horizon, 1, 1000, "steps the planner looks ahead").fixed_by(kFixedPlanner),
      int_field("samples", c.samples, 2, 4096, "action sequences the planner rolls out per iteration")
          .fixed_by(kFixedPlanner),
      int_field("iterations", c.iterations, 1, 50, "planner (cross-entropy) iterations per action")
          .changes_live(LiveSetting::planning),
      int_field("elites", c.elites, 1, 4096, "the best sequences each iteration refits its distributions to")
          .changes_live(LiveSetting::planning),
      float_field("plan_sigma", c.plan_sigma, 0, 2, true,
                  "the first iteration's spread of continuous actions, in half-ranges of the action box")
          .changes_live(LiveSetting::planning),
      int_field("block", c.block, 1, 1000, "steps each planned action is held (move blocking; at most horizon)")
          .fixed_by(kFixedPlanner),
      int_field("refine_sweeps", c.refine_sweeps, 0, 100,
                "after the sampling, sweeps of block-wise local search on the best sequence: each block's other "
                "discrete choices and its continuous values moved (to the bounds, and by a step that halves when no "
                "move helps)")
          .fixed_by(kFixedPlanner),
      int_field("value_states", c.value_states, 0, 4096,
                "after the planner's first iteration, a plan by fitted value iteration joins its candidates: "
                "backwards over the horizon, this many of the first iteration's rollouts' states at each step are "
                "valued by the best action of a grid, and a quadratic in the components the actions drive is fitted "
                "to them; 0: none (at most samples)")
          .fixed_by(kFixedPlanner),
      int_field("value_levels", c.value_levels, 2, 50,
                "the fitted-value plan's action grid: values per continuous dimension (the box's ends and evenly "
                "between), with every discrete choice")
          .fixed_by(kFixedPlanner),
      int_field("model_order", c.model_order, 2, 3,
                "the model's products of observation, action and discrete choice: 2 every pair, 3 also the triples "
                "(observation x action x choice) and each action value squared and cubed")
          .fixed_by(kFixedModel),
      float_field("forgetting", c.forgetting, 0.5, 1, false,
                  "the model's forgetting factor per transition: 1 is least squares over everything, below 1 "
                  "follows a plant that drifts")
          .fixed_by(kFixedModel),
      float_field("model_prior", c.model_prior, 0, 1e12, true,
                  "the model's initial covariance scale (large: the first transitions decide)")
          .fixed_by(kFixedModel),
      numbers_field("tariffs", c.tariffs,
                    "observation indices (a price) whose products with every feature the model also has, so a cost "
                    "of price times energy is in its class")
          .fixed_by(kFixedModel),
      numbers_field("exogenous", c.exogenous,
                    "observation indices the plant's actions do not drive (weather, loads, prices, the hour): a step's "
                    "forecast gives them ahead; without one the plan holds them at their present values")
          .fixed_by(kFixedModel),
      numbers_field("comfort_bands", c.comfort_bands,
                    "the reward's known part, groups of 4: observation index, low, high, price; a step whose next "
                    "observation is outside [low, high] costs price times the distance (the model learns the rest)")
          .fixed_by(kFixedModel),
      numbers_field("scheduled_comfort_bands", c.scheduled_comfort_bands,
                    "more of the reward's known part, bands that follow a schedule (occupied hours), groups of 7: "
                    "observation index, schedule index, low, high, low_off, high_off, price; a step that starts with "
                    "the schedule component above 0.5 is priced against [low, high], otherwise against "
                    "[low_off, high_off], as comfort_bands are")
          .fixed_by(kFixedModel),
      float_field("comfort_margin", c.comfort_margin, 0, 1e6, false,
                  "the planner prices every comfort band narrowed by this much on each side (in the band's units), "
                  "a back-off against the model's and the forecast's errors; the model still learns the reward "
                  "against the bands as given")
          .changes_live(LiveSetting::planning),
      int_field("learning_starts", c.learning_starts, 1, 1'000'000'000,
                "env steps of uniform random actions, from which the model is first identified, before planning")
          .fixed_by("it only decides when planning begins"),
      float_field("explore_probability", c.explore_probability, 0, 1, false,
                  "once planning: the probability that a step's action is a uniform random one instead (keeps the "
                  "model learning what the plan would not try)")
          .changes_live(LiveSetting::planning),
  };
  add_input_fields(fields, c.input);
  return fields;
}

ConsistencyError consistency_error(const MpcConfig& c) {
  auto error = [](std::string field, std::string why) { return ConsistencyError(std::pair{std::move(field), std::move(why)}); };
  if (c.elites > c.samples) {
    return error("elites", "elites = " + std::to_string(c.elites) + " is more than samples = " + std::to_string(c.samples));
  }
  if (c.value_states > c.samples) {
    return error("value_states", "value_states = " + std::to_string(c.value_states) + " is more than samples = " +
                                     std::to_string(c.samples) + " (it fits the states of the first iteration's samples)");
  }
  if (c.block > c.horizon) {
    return error("block", "block = " + std::to_string(c.block) + " is longer than horizon = " + std::to_string(c.horizon));
  }
  for (const auto& [name, values] : {std::pair{"tariffs", &c.tariffs}, std::pair{"exogenous", &c.exogenous}}) {
    if (auto why = index_error(name, *values)) return error(name, *why);
    for (std::size_t i = 0; i < values->size(); ++i) {
      if (std::find(values->begin(), values->begin() + static_cast<std::ptrdiff_t>(i), (*values)[i]) !=
          values->begin() + static_cast<std::ptrdiff_t>(i)) {
        return error(name, std::string(name) + " holds index " + number_text((*values)[i]) + " twice");
      }
    }
  }
  if (c.comfort_bands.size() % 4 != 0) {
    return error("comfort_bands", "comfort_bands holds " + std::to_string(c.comfort_bands.size()) +
                                      " numbers: expected groups of 4 (index, low, high, price)");
  }
  if (c.scheduled_comfort_bands.size() % 7 != 0) {
    return error("scheduled_comfort_bands",
                 "scheduled_comfort_bands holds " + std::to_string(c.scheduled_comfort_bands.size()) +
                     " numbers: expected groups of 7 (index, schedule index, low, high, low_off, high_off, price)");
  }
  // A band's index (and schedule), its ranges and its price: (name, group, values of the group).
  auto band_error = [&](const std::string& name, std::size_t group, const std::vector<double>& indices,
                        const std::vector<std::pair<double, double>>& ranges, double price) -> ConsistencyError {
    const std::string which = name + " group " + std::to_string(group);
    if (auto why = index_error(which + "'s index", indices)) return error(name, *why);
    for (const auto& [low, high] : ranges) {
      if (!(low <= high)) return error(name, which + ": low " + number_text(low) + " is above high " + number_text(high));
    }
    if (price < 0) {
      return error(name, which + ": price " + number_text(price) + " is negative (it is a cost per unit outside the band)");
    }
    return std::nullopt;
  };
  const auto& b = c.comfort_bands;
  for (std::size_t g = 0; g < b.size(); g += 4) {
    if (auto e = band_error("comfort_bands", g / 4 + 1, {b[g]}, {{b[g + 1], b[g + 2]}}, b[g + 3])) return e;
  }
  const auto& s = c.scheduled_comfort_bands;
  for (std::size_t g = 0; g < s.size(); g += 7) {
    if (auto e = band_error("scheduled_comfort_bands", g / 7 + 1, {s[g], s[g + 1]},
                            {{s[g + 2], s[g + 3]}, {s[g + 4], s[g + 5]}}, s[g + 6])) {
      return e;
    }
  }
  if (c.input.obs_scaling != ObsScaling::none) {
    return error("obs_scaling", "mpc takes observations as sent (obs_scaling none): its model is linear, and its "
                                "forecast and comfort bands are in the plant's own units");
  }
  if (c.input.reward_scaling != RewardScaling::fixed) {
    return error("reward_scaling", "mpc's rewards are scaled by reward_scale only (reward_scaling fixed): its comfort "
                                   "prices are in the same units");
  }
  return input_error(c.input);
}

}  // namespace tcrl::agents
