#include "service/guards.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

namespace tcrl::service {
namespace {

std::vector<float> per_dimension(const nlohmann::json& guards, const char* key, std::size_t dims) {
  if (!guards.contains(key)) return {};
  const nlohmann::json& v = guards.at(key);
  if (!v.is_array()) throw std::invalid_argument(std::string("guards.") + key + " must be an array of numbers");
  if (v.size() != dims) {
    throw std::invalid_argument(std::string("guards.") + key + " has " + std::to_string(v.size()) +
                                " values; the action has " + std::to_string(dims) + " continuous dimensions");
  }
  std::vector<float> values;
  for (const auto& x : v) {
    if (!x.is_number() || !std::isfinite(x.get<double>())) {
      throw std::invalid_argument(std::string("guards.") + key + " must hold finite numbers");
    }
    values.push_back(x.get<float>());
  }
  return values;
}

std::int64_t whole(const nlohmann::json& guards, const char* key, std::int64_t lo, std::int64_t hi) {
  const nlohmann::json& v = guards.at(key);
  if (!v.is_number_integer() || v.get<std::int64_t>() < lo || v.get<std::int64_t>() > hi) {
    throw std::invalid_argument(std::string("guards.") + key + " must be an integer in " + std::to_string(lo) + ".." +
                                std::to_string(hi));
  }
  return v.get<std::int64_t>();
}

constexpr std::int64_t kMaxSteps = 1'000'000'000;

}  // namespace

bool GuardConfig::empty() const {
  return action_low.empty() && action_high.empty() && max_change.empty() && !discrete_low && !discrete_high &&
         min_steps_between_changes == 0 && safe_ranges.empty() && fallback_hold_steps == 0;
}

GuardConfig parse_guards(const nlohmann::json& guards, int obs_dim, const agents::ActionSpace& space) {
  if (!guards.is_object()) throw std::invalid_argument("guards must be a map");
  static const std::set<std::string> known = {"action_low", "action_high", "max_change", "discrete_low", "discrete_high",
                                              "min_steps_between_changes", "safe_ranges", "fallback_hold_steps"};
  for (const auto& [key, value] : guards.items()) {
    if (known.count(key) == 0) {
      throw std::invalid_argument("guards has no field \"" + key.substr(0, 64) +
                                  "\" (it takes action_low, action_high, max_change, discrete_low, discrete_high, "
                                  "min_steps_between_changes, safe_ranges, fallback_hold_steps)");
    }
  }
  GuardConfig g;
  const std::size_t dims = space.low.size();
  g.action_low = per_dimension(guards, "action_low", dims);
  g.action_high = per_dimension(guards, "action_high", dims);
  g.max_change = per_dimension(guards, "max_change", dims);
  for (std::size_t j = 0; j < dims; ++j) {
    const float low = g.action_low.empty() ? space.low[j] : g.action_low[j];
    const float high = g.action_high.empty() ? space.high[j] : g.action_high[j];
    if (low < space.low[j] || high > space.high[j] || low > high) {
      throw std::invalid_argument("guards: dimension " + std::to_string(j) + "'s limits [" + std::to_string(low) + ", " +
                                  std::to_string(high) + "] must lie inside the action space [" +
                                  std::to_string(space.low[j]) + ", " + std::to_string(space.high[j]) + "], low <= high");
    }
    if (!g.max_change.empty() && !(g.max_change[j] > 0)) {
      throw std::invalid_argument("guards.max_change[" + std::to_string(j) + "] must be positive");
    }
  }
  const bool discrete = space.has_discrete();
  for (const char* key : {"discrete_low", "discrete_high", "min_steps_between_changes"}) {
    if (guards.contains(key) && !discrete) {
      throw std::invalid_argument(std::string("guards.") + key + " applies to a discrete choice, and this action has none");
    }
  }
  if (guards.contains("discrete_low")) g.discrete_low = static_cast<int>(whole(guards, "discrete_low", 0, space.n - 1));
  if (guards.contains("discrete_high")) g.discrete_high = static_cast<int>(whole(guards, "discrete_high", 0, space.n - 1));
  if (discrete && g.discrete_low.value_or(0) > g.discrete_high.value_or(space.n - 1)) {
    throw std::invalid_argument("guards.discrete_low is above guards.discrete_high");
  }
  if (guards.contains("min_steps_between_changes")) {
    g.min_steps_between_changes = static_cast<int>(whole(guards, "min_steps_between_changes", 0, kMaxSteps));
  }
  if (guards.contains("fallback_hold_steps")) {
    g.fallback_hold_steps = static_cast<int>(whole(guards, "fallback_hold_steps", 0, kMaxSteps));
  }
  if (guards.contains("safe_ranges")) {
    const nlohmann::json& ranges = guards.at("safe_ranges");
    if (!ranges.is_array() || ranges.size() > static_cast<std::size_t>(obs_dim) * 4) {
      throw std::invalid_argument("guards.safe_ranges must be an array of {obs, low, high} (a few per observation)");
    }
    for (std::size_t i = 0; i < ranges.size(); ++i) {
      const nlohmann::json& r = ranges[i];
      const std::string at = "guards.safe_ranges[" + std::to_string(i) + "]";
      if (!r.is_object() || !r.contains("obs") || !r.contains("low") || !r.contains("high") || r.size() != 3) {
        throw std::invalid_argument(at + " must be {\"obs\": index, \"low\": a, \"high\": b}");
      }
      if (!r.at("obs").is_number_integer() || r.at("obs").get<std::int64_t>() < 0 ||
          r.at("obs").get<std::int64_t>() >= obs_dim) {
        throw std::invalid_argument(at + ".obs must be an observation index 0.." + std::to_string(obs_dim - 1));
      }
      if (!r.at("low").is_number() || !r.at("high").is_number() || !std::isfinite(r.at("low").get<double>()) ||
          !std::isfinite(r.at("high").get<double>()) || !(r.at("low").get<double>() < r.at("high").get<double>())) {
        throw std::invalid_argument(at + " needs finite low < high");
      }
      g.safe_ranges.push_back({r.at("obs").get<int>(), r.at("low").get<double>(), r.at("high").get<double>()});
    }
  }
  return g;
}

nlohmann::json guards_json(const GuardConfig& g) {
  nlohmann::json json = nlohmann::json::object();
  if (!g.action_low.empty()) json["action_low"] = g.action_low;
  if (!g.action_high.empty()) json["action_high"] = g.action_high;
  if (!g.max_change.empty()) json["max_change"] = g.max_change;
  if (g.discrete_low) json["discrete_low"] = *g.discrete_low;
  if (g.discrete_high) json["discrete_high"] = *g.discrete_high;
  if (g.min_steps_between_changes > 0) json["min_steps_between_changes"] = g.min_steps_between_changes;
  if (!g.safe_ranges.empty()) {
    json["safe_ranges"] = nlohmann::json::array();
    for (const SafeRange& r : g.safe_ranges) json["safe_ranges"].push_back({{"obs", r.obs}, {"low", r.low}, {"high", r.high}});
  }
  if (g.fallback_hold_steps > 0) json["fallback_hold_steps"] = g.fallback_hold_steps;
  return json;
}

void start_episode(GuardState& state) {
  state.last_applied.reset();
  state.steps_since_discrete_change = 0;
  state.hold_remaining = 0;
  state.in_fallback = false;
}

void note_applied(GuardState& state, const agents::Action& applied) {
  const bool same = state.last_applied && state.last_applied->discrete == applied.discrete;
  state.steps_since_discrete_change = same ? state.steps_since_discrete_change + 1 : 1;
  state.last_applied = applied;
}

GuardDecision guard(const GuardConfig& g, GuardState& state, const std::vector<double>& raw_obs, agents::Action proposal) {
  GuardDecision d;
  for (const SafeRange& r : g.safe_ranges) {
    const double x = raw_obs[static_cast<std::size_t>(r.obs)];
    if (x < r.low || x > r.high) {
      if (d.why.empty()) {
        d.why = "obs[" + std::to_string(r.obs) + "] = " + std::to_string(x) + " is outside its safe range [" +
                std::to_string(r.low) + ", " + std::to_string(r.high) + "]";
      }
      d.fallback = true;
    }
  }
  if (d.fallback) {
    state.hold_remaining = g.fallback_hold_steps;
  } else if (state.hold_remaining > 0) {
    --state.hold_remaining;
    d.fallback = true;
  }
  d.entered_fallback = d.fallback && !state.in_fallback;
  if (!d.entered_fallback) d.why.clear();
  state.in_fallback = d.fallback;
  if (d.fallback) {
    d.action = std::move(proposal);  // the client applies its own and says which (applied_action)
    return d;
  }
  agents::Action a = std::move(proposal);
  // The rate limits first, then the bounds: when what the plant last received lies outside
  // the bounds (an incumbent's action, a wider action space), the bounds win.
  for (std::size_t j = 0; j < a.continuous.size(); ++j) {
    float value = a.continuous[j];
    if (!g.max_change.empty() && state.last_applied && j < state.last_applied->continuous.size()) {
      const float last = state.last_applied->continuous[j];
      value = std::clamp(value, last - g.max_change[j], last + g.max_change[j]);
    }
    if (!g.action_low.empty()) value = std::max(value, g.action_low[j]);
    if (!g.action_high.empty()) value = std::min(value, g.action_high[j]);
    if (value != a.continuous[j]) d.clipped = true;
    a.continuous[j] = value;
  }
  if (a.discrete >= 0) {
    const auto allowed = [&](int choice) {
      return choice >= g.discrete_low.value_or(choice) && choice <= g.discrete_high.value_or(choice);
    };
    const int limited = std::clamp(a.discrete, g.discrete_low.value_or(a.discrete), g.discrete_high.value_or(a.discrete));
    d.limited = limited != a.discrete;
    a.discrete = limited;
    if (state.last_applied && state.last_applied->discrete >= 0 && a.discrete != state.last_applied->discrete &&
        state.steps_since_discrete_change < g.min_steps_between_changes && allowed(state.last_applied->discrete)) {
      a.discrete = state.last_applied->discrete;
      d.held = true;
    }
  }
  d.action = std::move(a);
  return d;
}

GuardDecision guard_without_stream(const GuardConfig& g, const std::vector<double>& raw_obs, agents::Action proposal) {
  GuardState no_stream;
  GuardDecision d = guard(g, no_stream, raw_obs, std::move(proposal));
  if (d.fallback) {  // inside the bounds all the same, for a client that reads only the action
    GuardConfig bounds = g;
    bounds.safe_ranges.clear();
    bounds.fallback_hold_steps = 0;
    GuardState fresh;
    const GuardDecision bounded = guard(bounds, fresh, raw_obs, std::move(d.action));
    d.action = bounded.action;
    d.clipped = bounded.clipped;
    d.limited = bounded.limited;
  }
  return d;
}

}  // namespace tcrl::service
