#include "clients/presets.h"

#include <stdexcept>

#include "agents/session_presets.h"
#include "envs/cooling.h"
#include "envs/heating.h"

namespace tcrl::clients {

const std::vector<std::string>& preset_names() {
  static const std::vector<std::string> names = {"tcrl", "paper", "building-15min"};
  return names;
}

namespace {

// The mpc agent on a bundled building plant: the plant's exogenous signals, which its
// forecast gives, the price the energy's cost scales with, and the comfort band as the
// plant's reward prices it (envs/COOLING.md, envs/HEATING.md). Observations stay in their units: mpc scales
// nothing.
agents::Settings mpc_plant_settings(const std::string& env) {
  if (env.rfind("cooling", 0) == 0) {
    const double per_kelvin_step = envs::CoolingPlant::kComfortPrice * envs::CoolingPlant::kStepHours;
    const double low = envs::CoolingPlant::kComfortLow, high = envs::CoolingPlant::kComfortHigh;
    return {{"exogenous", std::vector<double>(envs::CoolingPlant::kExogenous.begin(), envs::CoolingPlant::kExogenous.end())},
            {"tariffs", std::vector<double>{4.0}},
            {"comfort_bands", std::vector<double>{0.0, low, high, per_kelvin_step, 1.0, low, high, per_kelvin_step}}};
  }
  if (env.rfind("heating", 0) == 0) {
    // The zone's band follows the occupancy (observation 8), read at the step's start as the
    // plant prices it (envs/HEATING.md); the price is observation 5.
    const double per_kelvin_step = envs::HeatingPlant::kComfortPrice * envs::HeatingPlant::kStepHours;
    const auto occupied = envs::HeatingPlant::comfort_band(true), empty = envs::HeatingPlant::comfort_band(false);
    return {{"exogenous", std::vector<double>(envs::HeatingPlant::kExogenous.begin(), envs::HeatingPlant::kExogenous.end())},
            {"tariffs", std::vector<double>{5.0}},
            {"scheduled_comfort_bands", std::vector<double>{0.0, 8.0, occupied[0], occupied[1], empty[0], empty[1],
                                                            per_kelvin_step}},
            // Chosen on training seeds 1-3 among 0, 0.1, 0.2 and 0.4 K (bench/RESULTS.md): the sun
            // the plant does not show and the weather's noise make the band's edge a gamble.
            {"comfort_margin", 0.1},
            // A stage held for an hour overshoots: with the plant's own equations the planner
            // loses to the thermostat at hour-long blocks and matches it at 15-minute ones
            // (training seeds 1-3, bench/RESULTS.md).
            {"block", 1.0},
            // Sampled sequences alone stay at the thermostat's level with the exact equations;
            // the fitted-value plan among the candidates closes about a third of the gap
            // (128 states against 32, 64 and 256; training seeds 1-3, bench/RESULTS.md).
            {"value_states", 128.0}};
  }
  return {};
}

}  // namespace

Preset preset(const std::string& name, const std::string& env, const std::string& algo) {
  if (algo == "mpc") {
    if (name == "paper") throw std::invalid_argument("preset paper has no settings for mpc (the paper has no planner)");
    // The plant's settings over the preset's: a plant may need its own planner setting.
    agents::Settings settings = agents::session_preset(name, algo);
    for (auto& [key, value] : mpc_plant_settings(env)) settings[key] = value;
    const int validate_every = name == "building-15min" ? 20 : 0;
    // On the heat pump the thermostat's action among the candidates closed more of the gap on
    // every training seed and kept seed 2 from failing; on the cooling plant it cost 6
    // points (bench/RESULTS.md, "The incumbent's action among the planner's candidates").
    const bool incumbent_candidate = env.rfind("heating", 0) == 0;
    return {std::move(settings), std::nullopt, std::nullopt, validate_every, incumbent_candidate};
  }
  // The server's preset for raw plant signals: the env's signals as they come, no ranges;
  // tcrl-train validates every 20 episodes (days) and evaluates the best policy it validated.
  if (name == "building-15min") {
    constexpr int kValidateEveryEpisodes = 20;
    return {agents::session_preset(name, algo), std::nullopt, std::nullopt, kValidateEveryEpisodes};
  }
  if (env.rfind("cooling", 0) == 0) {
    if (name == "paper") throw std::invalid_argument("preset paper has no settings for " + env + ": use tcrl");
    // The plant's signals in their units, scaled by their physical ranges (envs/COOLING.md):
    // zone temperatures °C, loads kW, price €/kWh, then the hour as sin and cos.
    return {{{"obs_scaling", std::string("range")},
             {"obs_low", std::vector<double>{18.0, 18.0, 0.0, 0.0, 0.0, -1.0, -1.0}},
             {"obs_high", std::vector<double>{27.0, 27.0, 60.0, 45.0, 0.5, 1.0, 1.0}}},
            std::nullopt,
            std::nullopt};
  }
  if (env.rfind("heating", 0) == 0) {
    if (name == "paper") throw std::invalid_argument("preset paper has no settings for " + env + ": use tcrl");
    // The office's signals by their physical ranges (envs/HEATING.md): zone, slab and outdoor
    // °C, electric W, today's Wh, price c/kWh, the hour as sin and cos, occupied; rewards
    // in cents, a tenth of them.
    return {{{"obs_scaling", std::string("range")},
             {"obs_low", std::vector<double>{12.0, 12.0, -15.0, 0.0, 0.0, 0.0, -1.0, -1.0, 0.0}},
             {"obs_high", std::vector<double>{28.0, 35.0, 20.0, 4000.0, 6.0e4, 50.0, 1.0, 1.0, 1.0}},
             {"reward_scale", 0.1}},
            std::nullopt,
            std::nullopt};
  }
  if (name == "tcrl") return {};
  if (name != "paper") {
    throw std::invalid_argument("preset \"" + name + "\" is unknown: expected tcrl, paper or building-15min");
  }
  // The agent settings are the server's paper preset (agents/session_presets.h).
  if (env == "pendulum") return {agents::session_preset("paper", "ddpg"), std::nullopt, std::nullopt};
  return {agents::session_preset("paper", "dqn"),
          -100.0,
          SolveRule{10, 490.0, false}};
}

}  // namespace tcrl::clients
