#include "clients/env_client/server_controller.h"

#include <cstdio>
#include <random>

#include "clients/residual.h"

#include <fstream>
#include <iostream>
#include <utility>

#include "proto/value_json.h"

namespace tcrl::clients {
namespace {

using proto::Array;
using proto::Map;
using proto::Value;

// Sent as float64 numbers: the server scales raw signals in double (obs_scaling).
Value obs_value(const std::vector<double>& obs) {
  proto::Array values;
  for (double v : obs) values.emplace_back(v);
  return Value(std::move(values));
}

// An integer, an array of numbers, or a hybrid {"discrete": k, "continuous": [...]}.
envs::EnvAction to_env_action(const Value& v) {
  if (const auto* i = v.get_if<std::int64_t>()) return {static_cast<int>(*i), {}};
  if (v.get_if<Map>() != nullptr) {
    const Value* k = v.find("discrete");
    const Value* c = v.find("continuous");
    if (k == nullptr || c == nullptr || k->get_if<std::int64_t>() == nullptr) {
      throw std::runtime_error("server sent a hybrid action without an integer discrete and a continuous part");
    }
    envs::EnvAction action = to_env_action(*c);
    action.discrete = static_cast<int>(*k->get_if<std::int64_t>());
    return action;
  }
  envs::EnvAction action;
  if (const auto* a = v.get_if<Array>()) {
    for (const Value& x : *a) {
      if (!x.is_number()) throw std::runtime_error("server sent a non-numeric action value");
      action.continuous.push_back(x.number());
    }
    return action;
  }
  throw std::runtime_error("server sent an action of type " + proto::type_name(v));
}

// An action as the protocol writes it: an integer, an array, or {"discrete", "continuous"}.
Value action_value(const envs::EnvAction& action) {
  Array continuous;
  for (double v : action.continuous) continuous.emplace_back(v);
  if (action.discrete >= 0 && !action.continuous.empty()) {
    return Value(Map{{"discrete", static_cast<std::int64_t>(action.discrete)}, {"continuous", std::move(continuous)}});
  }
  if (action.discrete >= 0) return Value(static_cast<std::int64_t>(action.discrete));
  return Value(std::move(continuous));
}

const Value& field(const Value& reply, const std::string& key) {
  const Value* v = reply.find(key);
  if (v == nullptr) throw std::runtime_error("server reply has no " + key);
  return *v;
}

Value setting_value(const agents::SettingValue& s) {
  struct Visitor {
    Value operator()(bool b) const { return Value(b); }
    Value operator()(double d) const { return Value(d); }
    Value operator()(const std::string& t) const { return Value(t); }
    Value operator()(const std::vector<double>& v) const {
      Array a;
      for (double d : v) a.emplace_back(d);
      return Value(std::move(a));
    }
  };
  return std::visit(Visitor{}, s);
}

}  // namespace

ServerController::ServerController(LazyPirateClient& client, std::string session, std::string actor,
                                   std::optional<envs::Incumbent> fallback)
    : client_(client), session_(std::move(session)), actor_(std::move(actor)), fallback_(std::move(fallback)) {}

void ServerController::check_restored(const Value& reply) {
  const Value* held = reply.find("stream_env_steps");
  if (held == nullptr || held->get_if<std::int64_t>() == nullptr) return;
  const std::int64_t lost = sent_transitions_ - *held->get_if<std::int64_t>();
  sent_transitions_ = *held->get_if<std::int64_t>();
  if (lost <= 0) return;
  lost_transitions_ += lost;
  std::cerr << "\nWARNING: session " << session_ << " holds " << lost << " fewer env steps of actor \"" << actor_
            << "\" than this client sent: tcrl-server restored it from an older checkpoint (a server killed between "
            << "checkpoints), or the stream expired (--actor-idle-seconds). The session went back by them and learns on "
            << "from where it is.\n";
}

envs::EnvAction ServerController::answer(const Value& reply, const std::vector<double>& obs) {
  envs::EnvAction action = to_env_action(field(reply, "action"));
  const Value* fallback = reply.find("fallback");
  if (fallback == nullptr || fallback->get_if<bool>() == nullptr || !*fallback->get_if<bool>()) return action;
  if (!fallback_) {
    throw std::runtime_error("session " + session_ + " answered fallback (an observation left its guard rails' safe "
                             "range), and this client has no incumbent controller to apply");
  }
  ++fallback_steps_;
  envs::EnvAction incumbent = (*fallback_)(obs);
  applied_ = incumbent;  // the next step tells the session what the plant received
  return incumbent;
}

void ServerController::add_lookahead(Map& request) const {
  if (steps_left_ > 0) request.emplace_back("steps_left", steps_left_);
  if (incumbent_) request.emplace_back("incumbent_action", action_value(*incumbent_));
  if (forecast_.empty()) return;
  Array rows;
  for (std::size_t k = 0; k < forecast_.size(); k += forecast_shape_.width) {
    Array row;
    for (std::size_t c = 0; c < forecast_shape_.width; ++c) row.emplace_back(forecast_[k + c]);
    rows.emplace_back(std::move(row));
  }
  request.emplace_back("forecast", std::move(rows));
}

envs::EnvAction ServerController::begin_episode(const std::vector<double>& obs) {
  evaluating_ = validation_round_.has_value();
  Map request{{"op", "step"}, {"session", session_}, {"actor", actor_}, {"obs", obs_value(obs)}, {"reset", true},
              {"seq", next_seq_++}, {"evaluation", evaluating_ ? Value(*validation_round_) : Value()}};
  add_lookahead(request);
  const Value reply = client_.call(std::move(request));
  // The stream was another connection's (a process before a restart, or one that shares the name).
  if (const Value* warning = reply.find("actor_warning"); warning && warning->get_if<std::string>()) {
    std::cerr << "warning: " << *warning->get_if<std::string>() << '\n';
  }
  check_restored(reply);
  return answer(reply, obs);
}

std::optional<envs::EnvAction> ServerController::step(const std::vector<double>& obs, double reward,
                                                      bool terminated, bool truncated) {
  Map request{{"op", "step"},      {"session", session_},       {"actor", actor_},
              {"obs", obs_value(obs)}, {"reward", reward},          {"terminated", terminated},
              {"truncated", truncated}, {"seq", next_seq_++}};
  if (applied_) request.emplace_back("applied_action", action_value(*std::exchange(applied_, std::nullopt)));
  if (!terminated && !truncated) add_lookahead(request);  // an ending step is not acted on
  const Value reply = client_.call(std::move(request));
  if (!evaluating_) ++sent_transitions_;  // evaluation steps are not learned
  check_restored(reply);  // a restored server took this step as its stream's first: it is lost too
  if (field(reply, "action").is_null()) return std::nullopt;
  return answer(reply, obs);
}

envs::EnvAction ServerController::greedy(const std::vector<double>& obs) {
  Map request{{"op", "act"}, {"session", session_}, {"obs", obs_value(obs)}, {"explore", false}};
  add_lookahead(request);
  const Value reply = client_.call(std::move(request));
  return to_env_action(field(reply, "action"));
}

void ServerController::act_with_kept() {
  field(client_.call({{"op", "configure"}, {"session", session_}, {"rollback", "acting"}}), "changes");
}

nlohmann::json ServerController::summary_fields() {
  const nlohmann::json stats = proto::to_json(field(client_.call({{"op", "stats"}, {"session", session_}}), "stats"));
  return {{"session", session_},
          {"actor", actor_},
          {"updates", stats["gradient_steps"]},
          {"target_updates", stats["target_updates"]},
          {"skipped_target_updates", stats["skipped_target_updates"]},
          {"last_td_loss", stats["last_td_loss"]},
          {"last_tc_loss", stats["last_tc_loss"]},
          {"session_env_steps", stats["env_steps"]},
          {"session_episodes", stats["episodes"]},
          {"applied_actions", stats["applied_actions"]},
          {"guards", stats["guards"]},
          {"fallback_steps", fallback_steps_},
          {"lost_env_steps", lost_transitions_},
          {"retries", client_.retries_used()}};
}

std::string create_session(LazyPirateClient& client, const RunOptions& options,
                           const agents::Settings& settings) {
  const envs::EnvSpec spec = learner_spec(options);
  Map action;  // {n}, {low, high}, or all three for a hybrid env
  if (spec.n_actions > 0) action.emplace_back("n", spec.n_actions);
  if (!spec.low.empty()) {
    Array low, high;
    for (double v : spec.low) low.emplace_back(v);
    for (double v : spec.high) high.emplace_back(v);
    action.emplace_back("low", std::move(low));
    action.emplace_back("high", std::move(high));
  }
  Map config;
  for (const auto& [key, value] : settings) config.emplace_back(key, setting_value(value));
  std::optional<Value> guards;
  if (!options.guards_file.empty()) {
    std::ifstream in(options.guards_file);
    if (!in) throw std::runtime_error("cannot read the guards file " + options.guards_file);
    try {
      guards = proto::from_json(nlohmann::json::parse(in));
    } catch (const nlohmann::json::exception& e) {
      throw std::runtime_error("the guards file " + options.guards_file + " is not valid JSON: " + e.what());
    }
  }
  // A create the client sends again (its reply was late) answers the session its first made.
  std::random_device entropy;
  char token[17];
  std::snprintf(token, sizeof token, "%08x%08x", entropy(), entropy());
  const Value reply = client.call({{"op", "create"},
                                   {"token", std::string(token)},
                                   {"algo", options.algo},
                                   {"obs_dim", spec.obs_dim},
                                   {"action", std::move(action)},
                                   {"seed", static_cast<std::int64_t>(options.seed)},
                                   {"config", std::move(config)},
                                   {"name", options.env + "-" + options.algo + "-seed" + std::to_string(options.seed)},
                                   {"guards", guards ? std::move(*guards) : Value()}});
  const auto* id = field(reply, "session").get_if<std::string>();
  if (id == nullptr) throw std::runtime_error("server reply's session is not a string");
  return *id;
}

}  // namespace tcrl::clients
