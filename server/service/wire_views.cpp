#include "service/wire_views.h"

#include <algorithm>
#include <chrono>

#include "proto/error.h"
#include "proto/fields.h"

namespace tcrl::service {

using proto::Array;
using proto::Map;
using proto::Value;

Value action_value(const agents::Action& a) {
  if (a.continuous.empty()) return Value(a.discrete);
  Array values;
  for (float v : a.continuous) values.emplace_back(static_cast<double>(v));
  if (a.discrete < 0) return Value(std::move(values));
  return Value(Map{{"discrete", a.discrete}, {"continuous", std::move(values)}});
}

agents::Action parse_action(const Value& v, const agents::ActionSpace& space, const std::string& field) {
  agents::Action action;
  if (space.is_hybrid()) {
    if (v.get_if<Map>() == nullptr) {
      throw proto::ProtocolError(proto::code::kBadField,
                                 field + " must be a hybrid action {\"discrete\": k, \"continuous\": [...]}");
    }
    agents::ActionSpace discrete = agents::ActionSpace::discrete(space.n);
    agents::ActionSpace box = agents::ActionSpace::box(space.low, space.high);
    action.discrete = parse_action(proto::required(v, "discrete"), discrete, field + ".discrete").discrete;
    action.continuous = parse_action(proto::required(v, "continuous"), box, field + ".continuous").continuous;
    return action;
  }
  if (space.has_discrete()) {
    const auto* i = v.get_if<std::int64_t>();
    if (i == nullptr || *i < 0 || *i >= space.n) {
      throw proto::ProtocolError(proto::code::kBadField, field + " must be an integer action in 0.." +
                                                             std::to_string(space.n - 1));
    }
    action.discrete = static_cast<int>(*i);
    return action;
  }
  action.continuous = proto::float_array(v, field, space.low.size());
  for (std::size_t j = 0; j < action.continuous.size(); ++j) {
    if (action.continuous[j] < space.low[j] || action.continuous[j] > space.high[j]) {
      throw proto::ProtocolError(proto::code::kBadField, field + "[" + std::to_string(j) + "] = " +
                                                             std::to_string(action.continuous[j]) +
                                                             " is outside the action box");
    }
  }
  return action;
}

Map stats_fields(const PublishedStats& published) {
  const agents::AgentStats& s = published.agent;
  Map m = {{"gradient_steps", s.gradient_steps},
           {"gradient_steps_owed", s.gradient_steps_owed},
           {"target_updates", s.target_updates},
           {"skipped_target_updates", s.skipped_target_updates},
           {"nonfinite_steps", s.nonfinite_steps},
           {"last_td_loss", static_cast<double>(s.last_td_loss)},
           {"last_tc_loss", static_cast<double>(s.last_tc_loss)},
           {"td_loss", published.smoothed_td_loss},
           {"tc_loss", published.smoothed_tc_loss},
           {"replay_size", s.replay_size},
           {"nets_finite", published.nets_finite},
           {"learning", s.learning},
           {"gradient_step_ms", 1e3 * published.gradient_step_seconds},
           {"learner_lane", published.lane}};
  if (s.epsilon) m.emplace_back("epsilon", static_cast<double>(*s.epsilon));
  if (s.noise_scale) m.emplace_back("noise_scale", static_cast<double>(*s.noise_scale));
  if (!s.noise_scales.empty()) {
    proto::Array scales;
    for (float v : s.noise_scales) scales.emplace_back(static_cast<double>(v));
    m.emplace_back("noise_scales", std::move(scales));
  }
  if (!s.model_rmse.empty()) {
    proto::Array errors;
    for (double v : s.model_rmse) errors.emplace_back(v);
    m.emplace_back("model_rmse", std::move(errors));
    proto::Array horizon_errors;
    for (double v : s.model_horizon_rmse) horizon_errors.emplace_back(v);
    m.emplace_back("model_horizon_error", Map{{"steps", s.model_horizon},
                                              {"windows", s.model_horizon_windows},
                                              {"rmse", std::move(horizon_errors)}});
  }
  return m;
}

Value inputs_value(const agents::InputScaler& scaler, std::size_t held) {
  const agents::InputConfig& c = scaler.config();
  Map m = {{"obs_scaling", agents::obs_scaling_name(c.obs_scaling)},
           {"scaled_as", agents::obs_scaling_name(scaler.mode())},
           {"reward_scale", static_cast<double>(c.reward_scale)},
           {"reward_scaling", agents::reward_scaling_name(c.reward_scaling)},
           {"reward_factor", scaler.reward_factor()},
           {"warming_up", scaler.warming_up()},
           {"warmup_steps", scaler.warmup_steps()},
           {"held_transitions", static_cast<std::int64_t>(held)}};
  if (scaler.mode() == agents::ObsScaling::running) {
    m.emplace_back("obs_count", scaler.count());
    m.emplace_back("obs_frozen", scaler.frozen());
    m.emplace_back("obs_mean", proto::number_array(scaler.mean()));
    m.emplace_back("obs_std", proto::number_array(scaler.std()));
  }
  return Value(std::move(m));
}

Map step_reply(const StepOutcome& outcome, bool repeated) {
  Map reply;
  if (outcome.episode_return) {
    reply.emplace_back("episode_return", *outcome.episode_return);
    reply.emplace_back("episode_length", outcome.episode_length);
  }
  reply.emplace_back("action", outcome.action ? action_value(*outcome.action) : Value());
  if (outcome.fallback) reply.emplace_back("fallback", true);
  if (outcome.guarded) reply.emplace_back("guarded", true);
  if (const auto& e = outcome.evaluation) {
    Map evaluation{{"episode", e->episode}, {"episodes", e->episodes}};
    if (e->mean_return) {
      evaluation.emplace_back("mean_return", *e->mean_return);
      evaluation.emplace_back("kept", e->kept);
    }
    reply.emplace_back("evaluation", std::move(evaluation));
  }
  if (repeated) reply.emplace_back("repeated", true);
  if (!outcome.actor_warning.empty()) reply.emplace_back("actor_warning", outcome.actor_warning);
  return reply;
}

namespace {

Value round_value(const std::optional<EvaluationRound>& round) {
  if (!round) return Value();
  return Map{{"mean_return", round->mean_return}, {"episodes", round->episodes},
             {"env_steps", round->env_steps},     {"gradient_steps", round->gradient_steps},
             {"time", round->time},               {"actor", round->actor}};
}

}  // namespace

Value evaluation_value(const EvaluationCounts& counts, const KeptBest& kept) {
  return Map{{"rounds", counts.rounds},
             {"abandoned_rounds", counts.abandoned_rounds},
             {"episodes", counts.episodes},
             {"env_steps", counts.env_steps},
             {"last", round_value(counts.last)},
             {"best", round_value(kept.round)},
             {"acting", kept.acting ? "best" : "learned"}};
}

Value checkpoint_value(const CheckpointStatus& status, bool unsaved) {
  Map m;
  m.reserve(7);  // also keeps GCC 12 from a false -Warray-bounds at -O3
  if (status.written_at) {
    const double age = std::chrono::duration<double>(std::chrono::system_clock::now() - *status.written_at).count();
    m.emplace_back("written_at", unix_seconds(*status.written_at));
    m.emplace_back("age_seconds", std::max(0.0, age));
    m.emplace_back("env_steps", status.env_steps);
    m.emplace_back("path", status.path);
  } else {
    m.emplace_back("written_at", Value());
  }
  m.emplace_back("unsaved", unsaved);
  if (!status.error.empty() && status.failed_at) {
    m.emplace_back("error", status.error);
    m.emplace_back("failed_at", unix_seconds(*status.failed_at));
  }
  return Value(std::move(m));
}

Value action_space_value(const agents::ActionSpace& space) {
  Map m;
  if (space.has_discrete()) m.emplace_back("n", space.n);
  if (!space.low.empty()) {
    m.emplace_back("low", proto::number_array(std::vector<double>(space.low.begin(), space.low.end())));
    m.emplace_back("high", proto::number_array(std::vector<double>(space.high.begin(), space.high.end())));
  }
  return Value(std::move(m));
}

void add_description(Map& m, const Session& session) {
  const SessionInfo& info = session.info();
  m.emplace_back("algo", info.spec.algo);
  m.emplace_back("name", info.name);
  m.emplace_back("obs_dim", info.spec.obs_dim);
  m.emplace_back("action", action_space_value(info.spec.action));
  m.emplace_back("seed", static_cast<std::int64_t>(info.spec.seed));
  Map config;
  for (const auto& [name, value] : session.effective_config()) config.emplace_back(name, value);
  m.emplace_back("config", std::move(config));
  m.emplace_back("created_at", session.book().created_at() > 0 ? Value(session.book().created_at()) : Value());
  m.emplace_back("last_active_at", session.book().last_active_at() > 0 ? Value(session.book().last_active_at()) : Value());
}

Value episode_value(std::int64_t episode, const EpisodeRecord& e) {
  return Value(Map{{"episode", episode},
                   {"return", e.episode_return},
                   {"length", e.length},
                   {"env_steps", e.env_steps >= 0 ? Value(e.env_steps) : Value()},
                   {"time", e.time > 0 ? Value(e.time) : Value()},
                   {"actor", e.actor}});
}

Map config_change_fields(const ConfigChange& change) {
  Array changes;
  for (const SettingChange& c : change.changes) changes.emplace_back(Map{{"name", c.name}, {"from", c.from}, {"to", c.to}});
  Map m = {{"time", change.time}, {"env_steps", change.env_steps}, {"changes", std::move(changes)}};
  if (!change.client.empty()) m.emplace_back("client", change.client);
  return m;
}

// msgpack float64 is 9 bytes, an int at most 9, an array header 5, and the envelope well
// under 64 plus the id.
std::size_t act_reply_bytes(std::size_t rows, const agents::ActionSpace& space) {
  const std::size_t action = (space.has_discrete() ? 9 : 0) + (space.low.empty() ? 0 : 5 + 9 * space.low.size()) +
                             (space.is_hybrid() ? 32 : 0);  // a hybrid map's keys
  return 5 + rows * action + 64 + 256;
}

}  // namespace tcrl::service
