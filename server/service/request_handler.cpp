#include "service/request_handler.h"

#include <spdlog/spdlog.h>

#include "agents/settings.h"
#include "codec.h"
#include "error.h"
#include "fields.h"
#include "service/checkpoint.h"

namespace tcrl::service {
namespace {

using proto::Array;
using proto::Map;
using proto::Value;

Value action_value(const agents::Action& a) {
  if (a.continuous.empty()) return Value(a.discrete);
  Array values;
  for (float v : a.continuous) values.emplace_back(static_cast<double>(v));
  return Value(std::move(values));
}

// The action a transition carries, checked against the session's space.
agents::Action parse_action(const Value& v, const agents::ActionSpace& space, const std::string& field) {
  agents::Action action;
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

Value stats_value(const agents::AgentStats& s) {
  Map m = {{"gradient_steps", s.gradient_steps},
           {"target_updates", s.target_updates},
           {"skipped_target_updates", s.skipped_target_updates},
           {"nonfinite_steps", s.nonfinite_steps},
           {"last_td_loss", static_cast<double>(s.last_td_loss)},
           {"last_tc_loss", static_cast<double>(s.last_tc_loss)}};
  if (s.epsilon) m.emplace_back("epsilon", static_cast<double>(*s.epsilon));
  if (s.noise_scale) m.emplace_back("noise_scale", static_cast<double>(*s.noise_scale));
  return Value(std::move(m));
}

}  // namespace

RequestHandler::RequestHandler(const ServerOptions& options, SessionRegistry& registry, Learner* learner)
    : options_(options), registry_(registry), learner_(learner) {}

std::string RequestHandler::error_reply(const Value& id, const std::string& code, const std::string& message) {
  return proto::encode(Value(Map{{"v", proto::kProtocolVersion},
                                 {"id", id},
                                 {"ok", false},
                                 {"error", Map{{"code", code}, {"message", message}}}}));
}

std::string RequestHandler::handle(std::string_view body) {
  Value id;
  try {
    const Value request = proto::decode(body, options_.max_message_bytes);
    const proto::Envelope envelope = proto::parse_envelope(request, id);
    Map reply = {{"v", proto::kProtocolVersion}, {"id", id}, {"ok", true}};
    for (auto& field : dispatch(envelope.op, request)) reply.push_back(std::move(field));
    return proto::encode(Value(std::move(reply)));
  } catch (const proto::ProtocolError& e) {
    spdlog::debug("request failed: {}: {}", e.code(), e.what());
    return error_reply(id, e.code(), e.what());
  } catch (const agents::ConfigError& e) {
    return error_reply(id, proto::code::kBadField, e.what());
  } catch (const std::invalid_argument& e) {
    return error_reply(id, proto::code::kBadField, e.what());
  } catch (const std::exception& e) {
    spdlog::error("internal error: {}", e.what());
    return error_reply(id, proto::code::kInternal, e.what());
  }
}

Map RequestHandler::dispatch(const std::string& op, const Value& body) {
  if (op == "hello") return hello();
  if (op == "create") return create(body);
  if (op == "act") return act(body);
  if (op == "step") return step(body);
  if (op == "observe") return observe(body);
  if (op == "stats") return stats(body);
  if (op == "list") return list();
  if (op == "close") return close(body);
  if (op == "save") return save(body);
  throw proto::ProtocolError(proto::code::kUnknownOp,
                             "op \"" + op.substr(0, 64) +
                                 "\" is unknown: expected hello, create, act, step, observe, stats, save, list or close");
}

Map RequestHandler::hello() {
  Array algos;
  for (const auto& a : agents::algorithm_names()) algos.emplace_back(a);
  Array ops;
  for (const char* op : {"hello", "create", "act", "step", "observe", "stats", "save", "list", "close"}) ops.emplace_back(op);
  return {{"server", "tcrl"},
          {"version", TCRL_VERSION},
          {"protocol", proto::kProtocolVersion},
          {"algos", std::move(algos)},
          {"ops", std::move(ops)},
          {"learner", options_.sync_learner ? "sync" : "async"},
          {"limits", Map{{"max_message_bytes", static_cast<std::int64_t>(options_.max_message_bytes)},
                         {"max_sessions", static_cast<std::int64_t>(options_.max_sessions)},
                         {"max_actors_per_session", static_cast<std::int64_t>(options_.max_actors_per_session)},
                         {"max_batch", static_cast<std::int64_t>(options_.max_batch)},
                         {"max_session_mb", static_cast<std::int64_t>(options_.max_session_mb)},
                         {"max_total_mb", static_cast<std::int64_t>(options_.max_total_mb)},
                         {"max_abs_value", proto::kMaxMagnitude}}}};
}

Map RequestHandler::create(const Value& body) {
  agents::AgentSpec spec;
  spec.algo = proto::string_field(body, "algo", 32);
  spec.obs_dim = static_cast<int>(proto::integer_field(body, "obs_dim", 1, 65536));
  const proto::ActionSpec action = proto::action_spec(proto::required(body, "action"), 4096);
  spec.action = {action.n, action.low, action.high};
  if (const Value* seed = body.find("seed"); seed && !seed->is_null()) {
    spec.seed = static_cast<std::uint64_t>(proto::integer_field(body, "seed", 0, INT64_MAX));
  }
  if (const Value* config = body.find("config")) {
    for (auto& [key, value] : proto::config_map(*config)) spec.settings[key] = value;
  }
  const std::string name = proto::optional_string(body, "name").value_or("");
  const double need_mb = static_cast<double>(agents::estimated_memory_bytes(spec)) / (1 << 20);
  if (need_mb > static_cast<double>(options_.max_session_mb)) {
    throw proto::ProtocolError(proto::code::kLimit,
                               "this session would take about " + std::to_string(static_cast<long long>(need_mb)) +
                                   " MiB (nets and replay buffer), the limit is " +
                                   std::to_string(options_.max_session_mb) + " MiB (--max-session-mb)");
  }
  double total_mb = need_mb;
  for (const auto& s : registry_.snapshot()) total_mb += static_cast<double>(s->memory_bytes()) / (1 << 20);
  if (total_mb > static_cast<double>(options_.max_total_mb)) {
    throw proto::ProtocolError(proto::code::kLimit,
                               "this session (about " + std::to_string(static_cast<long long>(need_mb)) +
                                   " MiB) would bring the server's sessions to about " +
                                   std::to_string(static_cast<long long>(total_mb)) + " MiB, the limit is " +
                                   std::to_string(options_.max_total_mb) + " MiB (--max-total-mb)");
  }
  const auto session = registry_.create(name, std::move(spec));
  spdlog::info("session {} created: {} {}", session->info().id, session->info().spec.algo, name);
  return {{"session", session->info().id}};
}

Map RequestHandler::act(const Value& body) {
  const auto session = registry_.find(proto::string_field(body, "session"));
  const auto& spec = session->info().spec;
  const proto::Observations obs =
      proto::observations(proto::required(body, "obs"), "obs", spec.obs_dim, options_.max_batch);
  const bool explore = proto::bool_field(body, "explore", true);
  const bool restart_noise = proto::bool_field(body, "reset", false);
  // One observation is a batch of one: row 0's act stream.
  const auto actions = session->act_batch(obs.values, obs.rows, explore, restart_noise);
  if (!obs.batch) return {{"action", action_value(actions.front())}};
  Array values;
  for (const auto& a : actions) values.push_back(action_value(a));
  return {{"action", std::move(values)}};
}

void RequestHandler::learn(Session& session, PendingTransition transition) {
  session.learn(std::move(transition), options_.sync_learner);
  if (learner_ != nullptr) {
    learner_->notify();
    session.wait_for_learner(options_.max_learner_lag);
  }
}

Map RequestHandler::step(const Value& body) {
  const auto session = registry_.find(proto::string_field(body, "session"));
  StepRequest request;
  request.actor = proto::optional_string(body, "actor", 128).value_or("default");
  request.obs = proto::float_array(proto::required(body, "obs"), "obs", session->info().spec.obs_dim);
  request.reset = proto::bool_field(body, "reset", false);
  request.explore = proto::bool_field(body, "explore", true);
  if (const Value* v = body.find("seq"); v && !v->is_null()) request.seq = proto::integer_field(body, "seq", 0, INT64_MAX);
  if (const Value* v = body.find("reward"); v && !v->is_null()) request.reward = proto::signal_field(body, "reward");
  request.terminated = proto::bool_field(body, "terminated", false);
  request.truncated = proto::bool_field(body, "truncated", false);

  auto& actors = session->actors();
  auto it = actors.find(request.actor);
  const bool starts_episode = request.reset || it == actors.end() || !it->second.prev_obs;
  if (!starts_episode && !request.reward) {
    throw proto::ProtocolError(proto::code::kBadField,
                               "reward is missing: a step that does not start an episode carries the previous "
                               "action's reward");
  }
  if (it == actors.end()) {
    if (actors.size() >= options_.max_actors_per_session) {
      throw proto::ProtocolError(proto::code::kLimit, "session has " + std::to_string(actors.size()) +
                                                          " actor streams, the --max-actors-per-session limit");
    }
    it = actors.emplace(request.actor, ActorStream{}).first;
  }
  ActorStream& stream = it->second;
  const auto seq = request.seq;
  if (seq && stream.last_seq) {
    if (*seq == *stream.last_seq && request.obs == stream.last_obs) {
      Map repeated = stream.last_reply;
      repeated.emplace_back("repeated", true);
      return repeated;
    }
    if (*seq <= *stream.last_seq && !request.reset) {
      throw proto::ProtocolError(proto::code::kBadField,
                                 "seq " + std::to_string(*seq) + " is not after actor \"" + request.actor +
                                     "\"'s last step (seq " + std::to_string(*stream.last_seq) +
                                     "): a retry must repeat its step exactly, and a restarted client starts "
                                     "with reset");
    }
  }
  std::vector<float> seen = seq ? request.obs : std::vector<float>{};
  Map reply = advance_stream(*session, stream, std::move(request));
  if (seq) {
    stream.last_seq = seq;
    stream.last_obs = std::move(seen);
    stream.last_reply = reply;
  }
  return reply;
}

// Forms the stream's transition (unless an episode starts), learns it and answers the next action.
Map RequestHandler::advance_stream(Session& session, ActorStream& stream, StepRequest request) {
  Map reply;
  if (request.reset || !stream.prev_obs) {
    stream.episode_return = 0.0;
    stream.episode_length = 0;
    session.begin_episode(stream.exploration);
  } else {
    learn(session, {*stream.prev_obs, stream.prev_action, *request.reward, request.obs, request.terminated,
                    request.truncated});
    stream.episode_return += *request.reward;
    ++stream.episode_length;
    if (request.terminated || request.truncated) {
      session.record_episode(stream.episode_return);
      reply.emplace_back("episode_return", stream.episode_return);
      reply.emplace_back("episode_length", stream.episode_length);
      stream.prev_obs.reset();
      reply.emplace_back("action", Value());
      return reply;
    }
  }
  stream.prev_action = session.act(request.obs, request.explore, stream.exploration);
  reply.emplace_back("action", action_value(stream.prev_action));
  stream.prev_obs = std::move(request.obs);
  return reply;
}

Map RequestHandler::observe(const Value& body) {
  const auto session = registry_.find(proto::string_field(body, "session"));
  const auto& spec = session->info().spec;
  const auto* list = proto::required(body, "transitions").get_if<Array>();
  if (list == nullptr) throw proto::ProtocolError(proto::code::kBadField, "transitions must be an array");
  if (list->size() > options_.max_batch) {
    throw proto::ProtocolError(proto::code::kLimit, "transitions has " + std::to_string(list->size()) +
                                                        " entries, the limit is " + std::to_string(options_.max_batch));
  }
  // All are validated before any is learned.
  std::vector<PendingTransition> transitions;
  for (std::size_t i = 0; i < list->size(); ++i) {
    const Value& t = (*list)[i];
    const std::string at = "transitions[" + std::to_string(i) + "].";
    if (t.get_if<Map>() == nullptr) throw proto::ProtocolError(proto::code::kBadField, at + " must be a map");
    PendingTransition p;
    p.obs = proto::float_array(proto::required(t, "obs"), at + "obs", spec.obs_dim);
    p.action = parse_action(proto::required(t, "action"), spec.action, at + "action");
    p.reward = proto::signal_field(t, "reward");
    p.next_obs = proto::float_array(proto::required(t, "next_obs"), at + "next_obs", spec.obs_dim);
    p.terminated = proto::bool_field(t, "terminated", false);
    p.truncated = proto::bool_field(t, "truncated", false);
    transitions.push_back(std::move(p));
  }
  for (auto& p : transitions) learn(*session, std::move(p));
  return {{"observed", static_cast<std::int64_t>(transitions.size())}};
}

Map RequestHandler::stats(const Value& body) {
  const auto session = registry_.find(proto::string_field(body, "session"));
  Map stats = std::get<Map>(stats_value(session->agent_stats()).data);
  Array returns;
  for (double r : session->returns()) returns.emplace_back(r);
  stats.emplace_back("env_steps", session->env_steps());
  stats.emplace_back("episodes", session->episodes());
  stats.emplace_back("returns", std::move(returns));
  stats.emplace_back("actors", static_cast<std::int64_t>(session->actors().size()));
  stats.emplace_back("pending_transitions", static_cast<std::int64_t>(session->pending()));
  stats.emplace_back("algo", session->info().spec.algo);
  stats.emplace_back("name", session->info().name);
  return {{"stats", std::move(stats)}};
}

Map RequestHandler::list() {
  Array sessions;
  for (const auto& s : registry_.snapshot()) {
    sessions.emplace_back(Map{{"session", s->info().id},
                              {"algo", s->info().spec.algo},
                              {"name", s->info().name},
                              {"obs_dim", s->info().spec.obs_dim},
                              {"env_steps", s->env_steps()},
                              {"episodes", s->episodes()}});
  }
  return {{"sessions", std::move(sessions)}};
}

Map RequestHandler::save(const Value& body) {
  const auto session = registry_.find(proto::string_field(body, "session"));
  if (options_.state_dir.empty()) {
    throw proto::ProtocolError(proto::code::kUnavailable,
                               "this server has no --state-dir; start it with one to save sessions");
  }
  const auto file = write_checkpoint(options_.state_dir, *session);
  return {{"session", session->info().id}, {"path", file.string()}, {"env_steps", session->env_steps()}};
}

Map RequestHandler::close(const Value& body) {
  const std::string id = proto::string_field(body, "session");
  registry_.close(id);
  if (!options_.state_dir.empty()) std::filesystem::remove(std::filesystem::path(options_.state_dir) / (id + ".ckpt"));
  spdlog::info("session {} closed", id);
  return {{"session", id}};
}

}  // namespace tcrl::service
